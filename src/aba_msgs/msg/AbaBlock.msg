# One block of simultaneously sampled axle-box accelerations, all channels (thesis 4.2.1: 25.6 kHz).
# A gap in `sequence` or in `first_sample_index` means lost samples; nothing is interpolated.

std_msgs/Header header          # stamp = acquisition time of the first sample (start time + first_sample_index / sample_rate_hz); frame_id = DAQ frame
uint64 sequence                 # block counter since the source started, +1 per block [-]
uint64 first_sample_index       # index of the first sample of this block since the source started [samples]
float64 sample_rate_hz          # sampling frequency [Hz]
uint32 samples_per_channel      # samples per channel in this block [-]
AbaChannel[] channels           # channel metadata, in the order of `data`
float32[] data                  # accelerations, channel-major: data[c * samples_per_channel + i] [m/s^2]
bool[] clipped                  # per channel: true when a sample of this block reached the channel's range [-]

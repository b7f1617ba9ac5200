# Static description of one accelerometer channel (thesis 4.2.1, 5.2.1).
# Sent inside every AbaBlock so a block is self-describing in a bag.

string name                 # unique channel name, e.g. "a1_left_z"
string unit                 # unit of the samples, always "m/s^2" for this suite
uint8 axle                  # axle index on the instrumented bogie, 1 = front axle in the coach's forward direction [-]
string side                 # "left" or "right", seen in the coach's forward direction
string axis                 # "vertical" or "longitudinal"
float64 offset_from_gps_m   # longitudinal position of the axle box relative to the GPS antenna, positive towards the coach's front [m]
float64 range_mps2          # full-scale range of the channel; a sample with |a| >= range is clipped [m/s^2]

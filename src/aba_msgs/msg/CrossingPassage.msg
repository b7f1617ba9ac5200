# One instrumented wheel passing one crossing: the ABA window whose origin is aligned with the
# wheel-crossing impact (thesis 5.2.1), with the metadata the detector needs.

uint8 DIRECTION_FACING = 0      # closure rail -> nose: wheel moves from the wing rail onto the nose (thesis 4.3.2)
uint8 DIRECTION_TRAILING = 1    # nose -> wing rail
uint8 WHEEL_LEADING = 0         # leading wheel of the bogie in the running direction (thesis 4.3.3)
uint8 WHEEL_REAR = 1

std_msgs/Header header          # stamp = time the wheel passes the impact (window origin)
string run_id                   # identifier of the measurement run
string crossing_id              # id from the crossing register
string crossing_type            # e.g. "54E1-1:9"
string track                    # track name from the register, may be empty
uint8 direction                 # DIRECTION_*
uint8 wheel                     # WHEEL_*
string channel_name             # AbaChannel.name of the window's channel
uint8 axle                      # AbaChannel.axle [-]
string side                     # AbaChannel.side
float64 speed_mps               # train speed at the crossing [m/s]
float64 latitude_deg            # nose tip latitude (WGS84) [deg]
float64 longitude_deg           # nose tip longitude (WGS84) [deg]
float64 sample_rate_hz          # [Hz]
uint64 first_sample_index       # index of aba[0] in the source's sample stream [samples]
uint32 impact_index             # index into aba of the wheel-crossing impact, the window origin [samples]
float32[] aba                   # vertical ABA window [m/s^2]
float32[] distance_m            # along-track distance of each sample from the nose tip, positive in the running direction [m]
float64 impact_distance_m       # distance_m at the impact: where after the nose tip (facing) the impact lies [m]
float64 position_sigma_m        # 1-sigma uncertainty of the fused along-track position at the crossing [m]
float64 alignment_shift_m       # shift of the origin by the signal-based impact refinement [m]
bool impact_where_expected      # localization integrity: the impact was found clearly, within max(3 position_sigma_m, the minimum search half-width) of where the fused position put it
bool complete                   # false when the window cannot be trusted; the reasons are in `flags`
string[] flags                  # reasons: "missing_samples", "clipped", "truncated", "position_uncertain", "impact_not_found",
                                # "passed_before_fix" (passed before the first GPS fix, placed back along the odometer: not assessed);
                                # informational, complete stays true: "standstill_cut" (a stand-still inside the window left out)

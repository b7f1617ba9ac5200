# One verdict per crossing and run from every instrumented wheel that passed it (issue 15), on
# topic crossings/health. The per-wheel CrossingAssessment messages stay as they are; this combines
# them: the normalized SAWP (eq. 5.3) of the wheels is averaged in log with the calibration's
# measured scatter as weights, and the thesis 5.3.3 thresholds give P(type 1) and P(type 2).
# Formula: crossing_detector/crossing_verdict.py. Levels as diagnostic_msgs/DiagnosticStatus.

uint8 OK = 0
uint8 WARN = 1
uint8 ERROR = 2
uint8 STALE = 3

std_msgs/Header header              # stamp: impact time of the first wheel of the pass
string run_id
string crossing_id
string crossing_type
uint8 direction                     # CrossingPassage.DIRECTION_*
string verdict                      # nominal | type1 | type2 | type1+type2 | not_assessed
float64 confidence                  # probability that the verdict is right [0-1]; 0 when not assessed
float64 p_type1                     # probability of degradation type 1 [0-1]; NaN when not assessed
float64 p_type2                     # probability of degradation type 2 [0-1]; NaN when not assessed
uint32 passages                     # wheel passages used (assessed)
uint32 wheels                       # wheel passages of this pass seen
float64 sawp_band1_at_impact        # combined normalized SAWP[band1] at the impact [-]; NaN when not assessed
float64 sawp_band2_at_impact        # combined normalized SAWP[band2] at the impact [-]
float64 type2_candidate             # combined highest second band-2 position [-]
float64 speed_mps                   # mean speed of the wheel passages [m/s]
float64 latitude_deg                # register nose tip [deg]
float64 longitude_deg
uint8 level
string message
string[] wheel_messages             # "<wheel> <channel>: <the wheel's verdict message>"

# Detector verdict for one CrossingPassage (thesis 5.2.1 eq. 5.1-5.3, rules of 5.3.3).
# SAWP values are normalized by gamma (eq. 5.3) and dimensionless.

uint8 CALIBRATION_OK = 0            # gamma found for type, direction, wheel and speed
uint8 CALIBRATION_MISSING = 1       # no calibration for this crossing type/direction/wheel: not assessed
uint8 CALIBRATION_OUT_OF_RANGE = 2  # calibrated, but speed outside the calibrated range: assessed, flagged
uint8 OK = 0                        # levels as diagnostic_msgs/DiagnosticStatus
uint8 WARN = 1
uint8 ERROR = 2
uint8 STALE = 3

std_msgs/Header header              # stamp copied from the passage (time of the impact)
string run_id
string crossing_id
string crossing_type
uint8 direction                     # CrossingPassage.DIRECTION_*
uint8 wheel                         # CrossingPassage.WHEEL_*
string channel_name
float64 speed_mps                   # [m/s]
float64 position_sigma_m            # localization integrity, copied from the passage: 1-sigma along-track position at the impact [m]
bool impact_where_expected          # ... and whether the impact was found where the position put it
bool assessed                       # false when the passage was incomplete or not calibrated: the verdicts are meaningless then
uint8 calibration_state             # CALIBRATION_*
float64 gamma                       # nominal SAWP[band1] at the impact used for normalization [(m/s^2)^2]
float64[2] band1_hz                 # first band, default 230-350 Hz [Hz]
float64[2] band2_hz                 # second band, default 460-650 Hz [Hz]
uint32 impact_index                 # index of the impact in the passage window [samples]
float64 sawp_band1_at_impact        # normalized SAWP[band1] at the impact [-]
float64 sawp_band2_at_impact        # normalized SAWP[band2] at the impact [-]
float32[] sawp_band1                # normalized SAWP[band1] along the window [-]
float32[] sawp_band2                # normalized SAWP[band2] along the window [-]
float32[] distance_m                # along-track distance of each sample from the nose tip [m]
bool type1_detected                 # uneven deformation between wing rail and nose (5.3.3 step 1)
float64 type1_severity              # >= 0, grows with both SAWP values at the impact [-]
bool type2_detected                 # local irregularity of the nose (5.3.3 step 2)
float64 type2_severity              # >= 0, grows with SAWP[band2] at the extra peaks [-]
uint32[] type2_indices              # window indices of the extra SAWP[band2] peaks [samples]
float32[] type2_distances_m         # their along-track distance from the nose tip [m]
uint8 level                         # OK / WARN / ERROR / STALE
string message                      # one human-readable line
string software_version

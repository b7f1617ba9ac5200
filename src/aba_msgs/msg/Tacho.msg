# Tachometer (wheel odometer) reading (thesis 5.2.1: "the tachometer is used to record train speed
# and ensure optimal positioning of the ABA signals").

int8 DIRECTION_UNKNOWN = 0
int8 DIRECTION_FORWARD = 1
int8 DIRECTION_REVERSE = -1

std_msgs/Header header          # stamp = time of the latest pulse edge counted in `pulses`
uint64 pulses                   # cumulative pulse count since start, both directions counted [-]
float64 distance_m              # cumulative signed distance since start from pulses, wheel diameter and direction [m]
float64 speed_mps               # speed from pulse timing, >= 0; 0 when no pulse for the stand-still timeout [m/s]
int8 direction                  # DIRECTION_* (from two-phase quadrature, else UNKNOWN or the configured direction)
uint32 pulses_per_revolution    # encoder pulses per wheel revolution [-]
float64 wheel_diameter_m        # wheel diameter used for distance [m]

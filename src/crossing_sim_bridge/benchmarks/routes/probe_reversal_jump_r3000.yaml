# Probe route E: a 20 deg curve of R 3000 m at 18 m/s, a 60 s stop with a 30 m GPS jump during the
# stand-still, a reversal 70 m after a crossing, and a GPS outage spanning the reversal.
base: ../../config/bench_base.yaml
name: probe_reversal_jump_r3000
seed: 42
route:
  points: [[52.45, 5.7], [52.459531, 5.715604], [52.465606, 5.736941]]
  corner_radius_m: 3000.0
  reverse_at_m: 2620.0
  reverse_dwell_s: 40.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 18.0]]
  decel_mps2: 1.0
  stops:
    - {at_m: 800.0, dwell_s: 60.0}
gps:
  jumps: [[70.0, 12.0, 30.0, -5.0]]
  outages: [[220.0, 70.0]]
crossings:
  - {id: E1, position_m: 300.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: E2, position_m: 600.0,  nose_side: right, orientation: trailing, state: type2}
  - {id: E3, position_m: 1200.0, nose_side: left,  orientation: facing,   state: type1}
  - {id: E4, position_m: 1700.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: E5, position_m: 2200.0, nose_side: left,  orientation: facing,   state: type2}
  - {id: E6, position_m: 2550.0, nose_side: right, orientation: trailing, state: type1}

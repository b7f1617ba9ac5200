# Probe route L: 3-5 m/s through crossings on R 250 m curves, a 40 s stop with the rear axle 0.3 m
# past a trailing nose tip, a 20 m GPS jump at 4 m/s, and a reversal 4 m after a crossing (the rear
# axle stands 2.75 m past its nose, inside its search margin) with the crossings passed again on the way back.
base: ../../config/bench_base.yaml
name: probe_low_speed_reversal
seed: 63
route:
  points: [[52.33, 6.0], [52.333147, 6.0], [52.335559, 6.003307], [52.338706, 6.003307], [52.341117, 6.0]]
  corner_radius_m: 250.0
  reverse_at_m: 1104.0
  reverse_dwell_s: 25.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 3.0], [300, 5.0], [700, 4.0]]
  decel_mps2: 0.5
  stops:
    - {at_m: 701.55, dwell_s: 40.0}
gps:
  jumps: [[120.0, 8.0, 20.0, 3.0]]
crossings:
  - {id: L1, position_m: 120.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: L2, position_m: 300.0,  nose_side: right, orientation: trailing, state: type1}
  - {id: L3, position_m: 480.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: L4, position_m: 700.0,  nose_side: right, orientation: trailing, state: nominal}
  - {id: L5, position_m: 900.0,  nose_side: left,  orientation: facing,   state: type2}
  - {id: L6, position_m: 1100.0, nose_side: right, orientation: facing,   state: nominal}

# Probe route O: a 30 m GPS offset lasting 80 s (the receiver still claims 1.5 m) over a 40 deg curve
# of R 800 m at 10 m/s, a 45 m jump of 5 s on the next curve, then a 40 s stop at a signal.
base: ../../config/bench_base.yaml
name: probe_offset80_r800
seed: 62
route:
  points: [[52.7, 6.05], [52.7, 6.064841], [52.709249, 6.08303], [52.710033, 6.097814]]
  corner_radius_m: 800.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 10.0]]
  decel_mps2: 0.5
  stops:
    - {at_m: 3000.0, dwell_s: 40.0}
gps:
  jumps: [[60.0, 80.0, 18.0, -24.0], [255.0, 5.0, 0.0, 45.0]]
crossings:
  - {id: O1, position_m: 300.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: O2, position_m: 700.0,  nose_side: right, orientation: trailing, state: type1}
  - {id: O3, position_m: 950.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: O4, position_m: 1200.0, nose_side: right, orientation: facing,   state: type2}
  - {id: O5, position_m: 1500.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: O6, position_m: 1900.0, nose_side: right, orientation: facing,   state: type1}
  - {id: O7, position_m: 2550.0, nose_side: left,  orientation: trailing, state: type2}
  - {id: O8, position_m: 2900.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: O9, position_m: 3300.0, nose_side: left,  orientation: trailing, state: nominal}

# Probe route F: four consecutive curves of R 300 m (60 deg left, 60 deg right, 60 deg right, 45 deg
# left) at 16 m/s; a 90 s tunnel over the S-curves, then a 40 m jump.
base: ../../config/bench_base.yaml
name: probe_scurves_r300
seed: 43
route:
  points: [[52.5, 5.8], [52.493709, 5.8], [52.490114, 5.7898], [52.485621, 5.7898], [52.482475, 5.798723],
           [52.470323, 5.804056]]
  corner_radius_m: 300.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 16.0]]
gps:
  outages: [[60.0, 90.0]]
  jumps: [[200.0, 8.0, -28.0, 28.0]]
crossings:
  - {id: F1, position_m: 300.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: F2, position_m: 650.0,  nose_side: right, orientation: trailing, state: type1}
  - {id: F3, position_m: 1100.0, nose_side: left,  orientation: facing,   state: type2}
  - {id: F4, position_m: 1480.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: F5, position_m: 1850.0, nose_side: left,  orientation: trailing, state: type2}
  - {id: F6, position_m: 2300.0, nose_side: right, orientation: facing,   state: type1}
  - {id: F7, position_m: 2650.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: F8, position_m: 3200.0, nose_side: right, orientation: facing,   state: type1}
  - {id: F9, position_m: 3700.0, nose_side: left,  orientation: trailing, state: type2}

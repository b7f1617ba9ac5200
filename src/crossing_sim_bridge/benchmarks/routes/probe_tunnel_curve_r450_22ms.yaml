# Probe route N: a 30 s tunnel over a whole 50 deg curve of R 450 m at 22 m/s (a crossing inside the
# curve, one after it), then a 30 deg S-bend and a 70 deg curve with GPS jumps (35 m, 25 m) on them.
base: ../../config/bench_base.yaml
name: probe_tunnel_curve_r450_22ms
seed: 61
route:
  points: [[52.62, 5.95], [52.625396, 5.95], [52.630599, 5.960213], [52.637359, 5.964266], [52.637359, 5.977598]]
  corner_radius_m: 450.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 22.0]]
gps:
  outages: [[15.0, 30.0]]
  jumps: [[64.0, 6.0, 21.0, -28.0], [100.0, 4.0, -25.0, 0.0]]
crossings:
  - {id: N1, position_m: 200.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: N2, position_m: 600.0,  nose_side: right, orientation: trailing, state: type1}
  - {id: N3, position_m: 900.0,  nose_side: left,  orientation: facing,   state: type2}
  - {id: N4, position_m: 1450.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: N5, position_m: 1850.0, nose_side: left,  orientation: trailing, state: type2}
  - {id: N6, position_m: 2250.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: N7, position_m: 2600.0, nose_side: left,  orientation: facing,   state: type1}
  - {id: N8, position_m: 2900.0, nose_side: right, orientation: facing,   state: nominal}

# Probe route Q: 12 m/s, a 52 s tunnel that starts on a straight and ends inside an 80 deg curve of
# R 220 m (69 deg of it unseen), a crossing in that curve 134 m before the exit and one 6 m after
# the exit; then a 50 deg curve and a 30 m jump.
base: ../../config/bench_base.yaml
name: probe_tunnel_ends_in_curve_r220
seed: 71
route:
  points: [[52.7, 6.0], [52.708085, 6.0], [52.709177, 5.989779], [52.7154, 5.983847]]
  corner_radius_m: 220.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 12.0]]
gps:
  outages: [[30.0, 52.0]]
  jumps: [[150.0, 5.0, 24.0, -18.0]]
crossings:
  - {id: Q1, position_m: 200.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: Q2, position_m: 600.0,  nose_side: right, orientation: trailing, state: type1}
  - {id: Q3, position_m: 850.0,  nose_side: left,  orientation: facing,   state: type2}
  - {id: Q4, position_m: 990.0,  nose_side: right, orientation: trailing, state: nominal}
  - {id: Q5, position_m: 1300.0, nose_side: left,  orientation: facing,   state: type1}
  - {id: Q6, position_m: 1550.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: Q7, position_m: 2100.0, nose_side: left,  orientation: trailing, state: type2}

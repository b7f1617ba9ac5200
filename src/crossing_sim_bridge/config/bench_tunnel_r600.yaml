# Benchmark route B: an S-curve of R 600 m (31 deg left, 31 deg right) at 20 m/s, inside a 120 s
# tunnel (no GPS), and three multipath jumps of 20, 35 and 50 m that claim the usual accuracy.
base: bench_base.yaml
name: bench_tunnel_r600
seed: 22
route:
  points: [[52.25, 5.4], [52.25, 5.42201], [52.255395, 5.436683], [52.255395, 5.458692],
           [52.255395, 5.479]]
  corner_radius_m: 600.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 20.0]]
gps:
  outages: [[60.0, 120.0]]
  jumps: [[20.0, 5.0, 20.0, 0.0], [195.0, 10.0, -25.0, 25.0], [235.0, 15.0, 0.0, -50.0]]
crossings:
  - {id: B1,  position_m: 200.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: B2,  position_m: 500.0,  nose_side: right, orientation: trailing, state: nominal}
  - {id: B3,  position_m: 900.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: B4,  position_m: 1600.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: B5,  position_m: 2100.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: B6,  position_m: 2600.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: B7,  position_m: 3300.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: B8,  position_m: 3900.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: B9,  position_m: 4100.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: B10, position_m: 4700.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: B11, position_m: 5000.0, nose_side: left,  orientation: facing,   state: nominal}

# Probe route S: 25 m/s, a 60 s tunnel (1500 m) over the end of a 45 deg left curve of R 600 m, a
# straight and a whole 75 deg right curve; crossings in the tunnel on the straight, in the second
# curve and at its end (90 m before the exit), one 3 m after the exit; then a 36 m jump.
base: ../../config/bench_base.yaml
name: probe_long_tunnel_sbend_r600_25ms
seed: 72
route:
  points: [[52.3, 5.5], [52.3, 5.517628], [52.308258, 5.531133], [52.301071, 5.551488]]
  corner_radius_m: 600.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 25.0]]
gps:
  outages: [[54.0, 60.0]]
  jumps: [[130.0, 5.0, -30.0, 20.0]]
crossings:
  - {id: S1, position_m: 500.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: S2, position_m: 1100.0, nose_side: right, orientation: trailing, state: type1}
  - {id: S3, position_m: 1700.0, nose_side: left,  orientation: facing,   state: type2}
  - {id: S4, position_m: 2300.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: S5, position_m: 2760.0, nose_side: left,  orientation: trailing, state: type2}
  - {id: S6, position_m: 2853.0, nose_side: right, orientation: facing,   state: type1}
  - {id: S7, position_m: 3300.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: S8, position_m: 3800.0, nose_side: right, orientation: facing,   state: type1}

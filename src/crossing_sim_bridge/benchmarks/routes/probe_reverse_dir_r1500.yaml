# Probe route G: run against the polyline (direction reverse), rear of the coach leading, 25 m/s,
# a 40 deg curve of R 1500 m, a 60 s stop 60 m after a crossing, a 25 m jump during the stand-still
# and a 45 m jump at speed.
base: ../../config/bench_base.yaml
name: probe_reverse_dir_r1500
seed: 44
route:
  points: [[52.55, 5.9], [52.567973, 5.9], [52.585181, 5.923709]]
  corner_radius_m: 1500.0
  direction: reverse
  altitude_m: 2.0
coach:
  front_leading: false
speed:
  unit: m/s
  profile: [[0, 25.0]]
  decel_mps2: 1.0
  stops:
    - {at_m: 2000.0, dwell_s: 60.0}
gps:
  jumps: [[130.0, 10.0, 0.0, 25.0], [200.0, 6.0, 45.0, 0.0]]
crossings:
  - {id: G1, position_m: 4200.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: G2, position_m: 3600.0, nose_side: right, orientation: trailing, state: type1}
  - {id: G3, position_m: 2900.0, nose_side: left,  orientation: facing,   state: type2}
  - {id: G4, position_m: 2060.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: G5, position_m: 1500.0, nose_side: left,  orientation: facing,   state: type1}
  - {id: G6, position_m: 900.0,  nose_side: right, orientation: trailing, state: type2}
  - {id: G7, position_m: 400.0,  nose_side: left,  orientation: facing,   state: nominal}

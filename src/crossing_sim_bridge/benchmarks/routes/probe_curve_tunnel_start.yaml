# Probe route M: the run starts on a 70 deg curve of R 500 m inside a 50 s tunnel (no GPS at all
# before 50 s) at 12 m/s: three crossings on the curve are passed before the first fix.
base: ../../config/bench_base.yaml
name: probe_curve_tunnel_start
seed: 64
route:
  points: [[52.34, 6.1], [52.34, 6.108822], [52.350141, 6.114856], [52.353738, 6.125043]]
  corner_radius_m: 500.0
  start_m: 300.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 12.0]]
gps:
  outages: [[0.0, 50.0]]
crossings:
  - {id: M1, position_m: 420.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: M2, position_m: 600.0,  nose_side: right, orientation: trailing, state: type1}
  - {id: M3, position_m: 780.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: M4, position_m: 1000.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: M5, position_m: 1400.0, nose_side: left,  orientation: trailing, state: type2}
  - {id: M6, position_m: 1800.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: M7, position_m: 2300.0, nose_side: left,  orientation: facing,   state: nominal}

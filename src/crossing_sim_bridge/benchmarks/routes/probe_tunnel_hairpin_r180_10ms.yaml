# Probe route T: 10 m/s, a 41 s tunnel over a whole 120 deg curve of R 180 m (a crossing in it, one
# at its end 25 m before the exit, one 2 m after the exit), then a 40 deg curve and a 30 s stop.
base: ../../config/bench_base.yaml
name: probe_tunnel_hairpin_r180_10ms
seed: 73
route:
  points: [[52.9, 6.2], [52.907186, 6.2], [52.903144, 6.211608], [52.904236, 6.221875]]
  corner_radius_m: 180.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 10.0]]
  decel_mps2: 0.6
  stops: [{at_m: 1750.0, dwell_s: 30.0}]
gps:
  outages: [[47.0, 41.0]]
crossings:
  - {id: T1, position_m: 250.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: T2, position_m: 640.0,  nose_side: right, orientation: trailing, state: type1}
  - {id: T3, position_m: 855.0,  nose_side: left,  orientation: facing,   state: type2}
  - {id: T4, position_m: 882.0,  nose_side: right, orientation: trailing, state: nominal}
  - {id: T5, position_m: 1200.0, nose_side: left,  orientation: facing,   state: type1}
  - {id: T6, position_m: 1450.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: T7, position_m: 2000.0, nose_side: left,  orientation: trailing, state: type2}

# Probe route P: an 80 deg curve of R 250 m, then a 120 s tunnel over a 25 deg curve of R 250 m at
# 14 m/s (three crossings inside, one in the curve), and a 50 m jump of 3 s in a 60 deg curve with a crossing.
base: ../../config/bench_base.yaml
name: probe_outage120_r250
seed: 63
route:
  points: [[52.78, 6.15], [52.784497, 6.15], [52.786839, 6.128037], [52.784046, 6.110804], [52.788497, 6.103444]]
  corner_radius_m: 250.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 14.0]]
gps:
  outages: [[80.0, 120.0]]
  jumps: [[222.0, 3.0, -30.0, 40.0]]
crossings:
  - {id: P1, position_m: 300.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: P2, position_m: 700.0,  nose_side: right, orientation: trailing, state: type1}
  - {id: P3, position_m: 1300.0, nose_side: left,  orientation: facing,   state: type2}
  - {id: P4, position_m: 1900.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: P5, position_m: 2500.0, nose_side: left,  orientation: trailing, state: type1}
  - {id: P6, position_m: 3000.0, nose_side: right, orientation: facing,   state: type2}
  - {id: P7, position_m: 3150.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: P8, position_m: 3550.0, nose_side: right, orientation: facing,   state: type1}

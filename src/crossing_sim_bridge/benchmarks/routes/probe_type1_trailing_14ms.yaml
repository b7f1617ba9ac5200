# Probe route U: 14 m/s, three type-1 crossings run over trailing between a nominal and a type-2
# facing one (seed 17), a 40 s GPS outage over the second and third; added by i16o: U4's first
# wheel, trusted (sigma 1 m), has its origin on the FE model's trailing after-response crest
# 0.16 m past the landing (docs/localizer.md "Probe routes").
base: ../../config/bench_base.yaml
name: probe_type1_trailing_14ms
seed: 17
route:
  points: [[52.7, 6.0], [52.712, 6.0], [52.713, 5.99]]
  corner_radius_m: 400.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 14.0]]
gps:
  outages: [[21.0, 40.0]]
crossings:
  - {id: U1, position_m: 150.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: U2, position_m: 450.0, nose_side: right, orientation: trailing, state: type1}
  - {id: U3, position_m: 700.0, nose_side: left,  orientation: trailing, state: type1}
  - {id: U4, position_m: 950.0, nose_side: right, orientation: trailing, state: type1}
  - {id: U5, position_m: 1200.0, nose_side: left, orientation: facing,   state: type2}

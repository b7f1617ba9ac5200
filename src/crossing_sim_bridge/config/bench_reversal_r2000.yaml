# Benchmark route C: a main line at 25 m/s with a 19 deg curve of R 2000 m, a 120 s station stop,
# and a reversal at 4000 m: the coach runs back to the start and passes every crossing again in
# the other orientation (facing <-> trailing, the other wheel leading, tacho direction reversed).
base: bench_base.yaml
name: bench_reversal_r2000
seed: 23
route:
  points: [[52.3, 5.5], [52.3, 5.536724], [52.306294, 5.566103]]
  corner_radius_m: 2000.0
  reverse_at_m: 4000.0
  reverse_dwell_s: 30.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 25.0]]
  decel_mps2: 1.0
  stops:
    - {at_m: 1500.0, dwell_s: 120.0}
crossings:
  - {id: C1, position_m: 300.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: C2, position_m: 700.0,  nose_side: right, orientation: trailing, state: nominal}
  - {id: C3, position_m: 1100.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: C4, position_m: 2000.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: C5, position_m: 2400.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: C6, position_m: 2700.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: C7, position_m: 3100.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: C8, position_m: 3500.0, nose_side: right, orientation: facing,   state: nominal}

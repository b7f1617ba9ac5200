# Benchmark route A: tight curves (R 190 m, a station throat) at 12 m/s: a 45 deg left-hand curve,
# an S-curve (45 deg right, then straight), another 45 deg right-hand curve; one 30 s stop at a signal.
base: bench_base.yaml
name: bench_curves_r190
seed: 21
route:
  points: [[52.2, 5.3], [52.2, 5.308794], [52.202698, 5.313191], [52.202698, 5.317588],
           [52.202698, 5.326382], [52.199101, 5.332244]]
  corner_radius_m: 190.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 12.0]]
  decel_mps2: 0.6
  stops:
    - {at_m: 1500.0, dwell_s: 30.0}
crossings:
  - {id: A1,  position_m: 150.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: A2,  position_m: 400.0,  nose_side: right, orientation: trailing, state: nominal}
  - {id: A3,  position_m: 580.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: A4,  position_m: 800.0,  nose_side: right, orientation: facing,   state: nominal}
  - {id: A5,  position_m: 1000.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: A6,  position_m: 1200.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: A7,  position_m: 1800.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: A8,  position_m: 2000.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: A9,  position_m: 1900.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: A10, position_m: 2300.0, nose_side: right, orientation: trailing, state: nominal}

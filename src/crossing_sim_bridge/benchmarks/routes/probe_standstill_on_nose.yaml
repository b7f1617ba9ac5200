# Probe route D2: route D with the stand-still 0.75 m past the nose tip for the front axle: its impact
# falls in the braking at 0.7 m/s, the passage window spans the 45 s stand-still.
base: ../../config/bench_base.yaml
name: probe_standstill_on_nose
seed: 41
route:
  points: [[52.4, 5.6], [52.4, 5.608815], [52.40629, 5.608815], [52.40629, 5.616162], [52.402788, 5.619468],
           [52.402788, 5.625345], [52.408864, 5.628008]]
  corner_radius_m: 150.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 8.0]]
  decel_mps2: 0.5
  stops:
    - {at_m: 1499.5, dwell_s: 45.0}
crossings:
  - {id: D1, position_m: 200.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: D2, position_m: 450.0,  nose_side: right, orientation: trailing, state: type1}
  - {id: D3, position_m: 900.0,  nose_side: left,  orientation: facing,   state: type2}
  - {id: D4, position_m: 1500.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: D5, position_m: 1700.0, nose_side: left,  orientation: facing,   state: type1}
  - {id: D6, position_m: 2000.0, nose_side: right, orientation: trailing, state: type2}
  - {id: D7, position_m: 2400.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: D8, position_m: 2800.0, nose_side: right, orientation: facing,   state: type1}
  - {id: D9, position_m: 3000.0, nose_side: left,  orientation: facing,   state: nominal}

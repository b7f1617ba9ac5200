# Probe route J: stops at four positions relative to a crossing at 10 m/s on R 400 m curves: the
# front axle 0.6 m before a nose (its impact comes after the departure), between the axles (front
# 1.5 m past, rear 1.0 m before a nose) for 5 minutes, 0.1 m before a trailing nose tip (its drop
# onto the wing rail already happened), and just past the landing point (front +0.5 m, rear -2.0 m).
base: ../../config/bench_base.yaml
name: probe_stops_at_noses
seed: 61
route:
  points: [[52.31, 5.8], [52.31, 5.810285], [52.305954, 5.818164], [52.305954, 5.828449], [52.309551, 5.838629]]
  corner_radius_m: 400.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 10.0]]
  decel_mps2: 0.7
  stops:
    - {at_m: 598.15, dwell_s: 20.0}
    - {at_m: 900.25, dwell_s: 300.0}
    - {at_m: 1198.65, dwell_s: 60.0}
    - {at_m: 1799.25, dwell_s: 8.0}
crossings:
  - {id: J1, position_m: 300.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: J2, position_m: 600.0,  nose_side: right, orientation: facing,   state: type1}
  - {id: J3, position_m: 900.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: J4, position_m: 1200.0, nose_side: right, orientation: trailing, state: type2}
  - {id: J5, position_m: 1500.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: J6, position_m: 1800.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: J7, position_m: 2200.0, nose_side: left,  orientation: trailing, state: type1}
  - {id: J8, position_m: 2600.0, nose_side: right, orientation: facing,   state: nominal}

# Short route for tests (about 33 s simulated): three crossings, both directions, three states.
# Format: scenario_example.yaml.
name: short
seed: 7
start_time: "2026-03-01T10:00:00Z"
route:
  points: [[52.0900, 5.1100], [52.0914, 5.1123], [52.0919, 5.1137]]
  altitude_m: 2.0
speed:
  along: distance
  unit: km/h
  profile: [[0, 34], [120, 34], [160, 38]]
coach:
  wheel_diameter_m: 0.92
  wheel_diameter_error: 0.004
  channels:
    - {name: a1_left_z,  axle: 1, side: left,  axis: vertical,     offset_from_gps_m: 1.25}
    - {name: a1_right_z, axle: 1, side: right, axis: vertical,     offset_from_gps_m: 1.25}
    - {name: a2_left_z,  axle: 2, side: left,  axis: vertical,     offset_from_gps_m: -1.25}
    - {name: a2_right_z, axle: 2, side: right, axis: vertical,     offset_from_gps_m: -1.25}
    - {name: a1_left_x,  axle: 1, side: left,  axis: longitudinal, offset_from_gps_m: 1.25, range_mps2: 250.0}
    - {name: a1_right_x, axle: 1, side: right, axis: longitudinal, offset_from_gps_m: 1.25, range_mps2: 250.0}
    - {name: a2_left_x,  axle: 2, side: left,  axis: longitudinal, offset_from_gps_m: -1.25, range_mps2: 250.0}
    - {name: a2_right_x, axle: 2, side: right, axis: longitudinal, offset_from_gps_m: -1.25, range_mps2: 250.0}
crossings:
  - {id: S1, type: 54E1-1:9, position_m: 80.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: S2, type: 54E1-1:9, position_m: 170.0, nose_side: right, orientation: trailing, state: type1}
  - {id: S3, type: 54E1-1:9, position_m: 260.0, nose_side: right, orientation: facing,   state: type2}
welds:
  spacing_m: 25.0
gps:
  rate_hz: 10.0
  sigma_m: 1.5
  outages: [[20.0, 3.0]]
tacho:
  rate_hz: 50.0
  pulses_per_revolution: 100

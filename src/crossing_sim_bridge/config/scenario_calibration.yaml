# Calibration run (about 3 min simulated): eight nominal 54E1-1:9 crossings, two per combination
# of direction (facing / trailing) and speed (28 / 36 km/h, thesis Table 4.1), each passed by the
# leading and the rear wheel, so a nominal SAWP gamma per crossing type, direction, wheel and
# speed (thesis 5.2.1 eq. 5.3, 5.3.3) can be fitted. Format: scenario_example.yaml.
name: calibration
seed: 5
start_time: "2026-02-01T09:00:00Z"
route:
  points: [[52.0500, 4.9000], [52.0560, 4.9100], [52.0590, 4.9200]]
  altitude_m: 1.0
speed:
  along: distance
  unit: km/h
  profile: [[0, 28], [760, 28], [860, 36]]
coach:
  wheel_diameter_m: 0.92
  wheel_diameter_error: 0.002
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
  # 28 km/h
  - {id: CAL1, type: 54E1-1:9, position_m: 150.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: CAL2, type: 54E1-1:9, position_m: 300.0,  nose_side: right, orientation: trailing, state: nominal}
  - {id: CAL3, type: 54E1-1:9, position_m: 450.0,  nose_side: right, orientation: facing,   state: nominal}
  - {id: CAL4, type: 54E1-1:9, position_m: 600.0,  nose_side: left,  orientation: trailing, state: nominal}
  # 36 km/h
  - {id: CAL5, type: 54E1-1:9, position_m: 1000.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: CAL6, type: 54E1-1:9, position_m: 1150.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: CAL7, type: 54E1-1:9, position_m: 1300.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: CAL8, type: 54E1-1:9, position_m: 1450.0, nose_side: left,  orientation: trailing, state: nominal}
welds:
  spacing_m: 30.0
gps:
  rate_hz: 10.0
  sigma_m: 1.5
tacho:
  rate_hz: 50.0
  pulses_per_revolution: 100

# Calibration run (about 4.5 min simulated): 32 nominal 54E1-1:9 crossings, eight at each of four
# speeds that span the line speeds (26, 31, 35.5 and 40 km/h; thesis Table 4.1 measured 28 and 36),
# four facing and four trailing per speed, each passed by the leading and the rear wheel: 16 nominal
# references per crossing type, direction and wheel, so gamma's speed model (thesis 5.2.1 eq. 5.3,
# 4.3.1-4.3.3) is fitted over the speeds it is used at and its scatter is measured (issue 15: with
# two references at each of two speeds the fitted exponents were off by up to a factor of five,
# and the rear wheel, whose response sits lower above the background, most).
# A straight line, so every crossing is passed on plain, well-located track. Format: scenario_example.yaml.
name: calibration
seed: 5
start_time: "2026-02-01T09:00:00Z"
route:
  points: [[52.0500, 4.9000], [52.0660, 4.9290]]
  altitude_m: 1.0
speed:
  along: distance
  unit: km/h
  profile: [[0, 26], [560, 26], [640, 31], [1160, 31], [1240, 35.5], [1760, 35.5], [1840, 40]]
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
  # 26 km/h
  - {id: CAL1, type: 54E1-1:9, position_m: 100.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: CAL2, type: 54E1-1:9, position_m: 160.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: CAL3, type: 54E1-1:9, position_m: 220.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: CAL4, type: 54E1-1:9, position_m: 280.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: CAL5, type: 54E1-1:9, position_m: 340.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: CAL6, type: 54E1-1:9, position_m: 400.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: CAL7, type: 54E1-1:9, position_m: 460.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: CAL8, type: 54E1-1:9, position_m: 520.0, nose_side: left,  orientation: trailing, state: nominal}
  # 31 km/h
  - {id: CAL9, type: 54E1-1:9, position_m: 700.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: CAL10, type: 54E1-1:9, position_m: 760.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: CAL11, type: 54E1-1:9, position_m: 820.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: CAL12, type: 54E1-1:9, position_m: 880.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: CAL13, type: 54E1-1:9, position_m: 940.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: CAL14, type: 54E1-1:9, position_m: 1000.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: CAL15, type: 54E1-1:9, position_m: 1060.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: CAL16, type: 54E1-1:9, position_m: 1120.0, nose_side: left,  orientation: trailing, state: nominal}
  # 35.5 km/h
  - {id: CAL17, type: 54E1-1:9, position_m: 1300.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: CAL18, type: 54E1-1:9, position_m: 1360.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: CAL19, type: 54E1-1:9, position_m: 1420.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: CAL20, type: 54E1-1:9, position_m: 1480.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: CAL21, type: 54E1-1:9, position_m: 1540.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: CAL22, type: 54E1-1:9, position_m: 1600.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: CAL23, type: 54E1-1:9, position_m: 1660.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: CAL24, type: 54E1-1:9, position_m: 1720.0, nose_side: left,  orientation: trailing, state: nominal}
  # 40 km/h
  - {id: CAL25, type: 54E1-1:9, position_m: 1900.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: CAL26, type: 54E1-1:9, position_m: 1960.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: CAL27, type: 54E1-1:9, position_m: 2020.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: CAL28, type: 54E1-1:9, position_m: 2080.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: CAL29, type: 54E1-1:9, position_m: 2140.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: CAL30, type: 54E1-1:9, position_m: 2200.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: CAL31, type: 54E1-1:9, position_m: 2260.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: CAL32, type: 54E1-1:9, position_m: 2320.0, nose_side: left,  orientation: trailing, state: nominal}
welds:
  spacing_m: 30.0
gps:
  rate_hz: 10.0
  sigma_m: 1.5
tacho:
  rate_hz: 50.0
  pulses_per_revolution: 100

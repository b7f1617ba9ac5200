# The demo route (about 2.7 min simulated): six 54E1-1:9 crossings in different states, passed
# facing and trailing, at 28 km/h on the first half and 36 km/h on the second (thesis Table 4.1),
# a GPS outage (a tunnel) and welds every ~30 m, two of them beside each crossing (Figure 5.5).
#
# Degraded then repaired (thesis 5.4): D6 is degraded (state type2) here; the same route is run
# again after the repair by scenario_demo_repaired.yaml (D6 state repaired, everything else equal
# apart from the seed). A run has one state per crossing, so the repair is a second run over the
# same register (same ids, positions and headings). Format: scenario_example.yaml.
name: demo
seed: 11
start_time: "2026-03-01T10:00:00Z"
route:
  points: [[52.1000, 5.0500], [52.1040, 5.0600], [52.1058, 5.0680]]
  direction: forward
  altitude_m: 3.0
speed:
  along: distance
  unit: km/h
  profile: [[0, 28], [620, 28], [720, 36]]
coach:
  wheel_diameter_m: 0.92
  wheel_diameter_error: 0.003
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
  - {id: D1, type: 54E1-1:9, position_m: 120.0,  nose_side: left,  orientation: facing,   state: nominal, track: "1"}
  - {id: D2, type: 54E1-1:9, position_m: 300.0,  nose_side: right, orientation: facing,   state: type1,   track: "1"}
  - {id: D3, type: 54E1-1:9, position_m: 480.0,  nose_side: left,  orientation: trailing, state: nominal, track: "1"}
  # 36 km/h
  - {id: D4, type: 54E1-1:9, position_m: 820.0,  nose_side: right, orientation: trailing, state: type2,   track: "1"}
  - {id: D5, type: 54E1-1:9, position_m: 1000.0, nose_side: left,  orientation: facing,   state: nominal, track: "1"}
  - {id: D6, type: 54E1-1:9, position_m: 1200.0, nose_side: right, orientation: facing,   state: type2,   track: "1"}
welds:
  spacing_m: 30.0
gps:
  rate_hz: 10.0
  sigma_m: 1.5
  correlation_s: 5.0
  outages: [[60.0, 6.0]]
tacho:
  rate_hz: 50.0
  pulses_per_revolution: 100

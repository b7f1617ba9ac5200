# Benchmark route (issue 15; about 7.5 min simulated): 60 54E1-1:9 crossings on a 4.1 km line
# with three curves (radius 1500-2000 m), 40 nominal, 8 type 1, 8 type 2 and 4 repaired, passed
# facing and trailing, at 26-40 km/h (the speed profile sweeps the range twice), a 40 s GPS outage
# (a tunnel over five crossings) and welds every ~30 m. States, orientations and nose sides were
# drawn at random once (numpy seed 15); the benchmark script re-draws them per seed through a
# derived scenario (`base: scenario_benchmark.yaml`). Only the vertical channels are recorded (the
# detector reads those), which halves the bag. Format: scenario_example.yaml.
name: benchmark
seed: 1
start_time: "2026-04-01T08:00:00Z"
route:
  points:
    - [52.200000, 5.200000]
    - [52.200225, 5.200633]
    - [52.200449, 5.201267]
    - [52.200674, 5.201900]
    - [52.200899, 5.202533]
    - [52.201123, 5.203167]
    - [52.201348, 5.203800]
    - [52.201573, 5.204433]
    - [52.201797, 5.205067]
    - [52.202022, 5.205700]
    - [52.202247, 5.206333]
    - [52.202471, 5.206967]
    - [52.202696, 5.207600]
    - [52.202934, 5.208221]
    - [52.203184, 5.208829]
    - [52.203446, 5.209422]
    - [52.203721, 5.210001]
    - [52.204007, 5.210565]
    - [52.204304, 5.211113]
    - [52.204613, 5.211645]
    - [52.204932, 5.212160]
    - [52.205262, 5.212657]
    - [52.205601, 5.213136]
    - [52.205941, 5.213615]
    - [52.206281, 5.214093]
    - [52.206620, 5.214572]
    - [52.206960, 5.215051]
    - [52.207299, 5.215530]
    - [52.207639, 5.216009]
    - [52.207979, 5.216488]
    - [52.208318, 5.216967]
    - [52.208658, 5.217446]
    - [52.208998, 5.217925]
    - [52.209337, 5.218404]
    - [52.209677, 5.218883]
    - [52.210017, 5.219362]
    - [52.210356, 5.219840]
    - [52.210688, 5.220333]
    - [52.211013, 5.220839]
    - [52.211330, 5.221358]
    - [52.211638, 5.221890]
    - [52.211938, 5.222434]
    - [52.212230, 5.222990]
    - [52.212513, 5.223558]
    - [52.212788, 5.224137]
    - [52.213053, 5.224728]
    - [52.213310, 5.225328]
    - [52.213557, 5.225940]
    - [52.213794, 5.226561]
    - [52.214032, 5.227182]
    - [52.214269, 5.227803]
    - [52.214507, 5.228423]
    - [52.214744, 5.229044]
    - [52.214982, 5.229665]
    - [52.215219, 5.230286]
    - [52.215457, 5.230907]
    - [52.215694, 5.231528]
    - [52.215932, 5.232149]
    - [52.216169, 5.232770]
    - [52.216417, 5.233381]
    - [52.216676, 5.233979]
    - [52.216944, 5.234566]
    - [52.217222, 5.235140]
    - [52.217510, 5.235702]
    - [52.217808, 5.236250]
    - [52.218115, 5.236785]
    - [52.218430, 5.237305]
    - [52.218755, 5.237811]
    - [52.219088, 5.238302]
    - [52.219429, 5.238778]
    - [52.219779, 5.239239]
    - [52.220128, 5.239699]
    - [52.220477, 5.240159]
    - [52.220826, 5.240620]
    - [52.221176, 5.241080]
    - [52.221525, 5.241540]
    - [52.221874, 5.242001]
    - [52.222223, 5.242461]
    - [52.222573, 5.242921]
    - [52.222922, 5.243382]
    - [52.223271, 5.243842]
    - [52.223620, 5.244303]
    - [52.223970, 5.244763]
  corner_radius_m: 1400.0   # the points sample the curves every 50 m: arcs of 1400 m at the vertices
                            # rebuild them (a smaller radius would make chords with tight fillets)
  direction: forward
  start_m: 0.0
  end_m: 4000.0
  altitude_m: 5.0
speed:
  along: distance
  unit: km/h
  profile: [[0, 30], [400, 26], [800, 33], [1300, 40], [1700, 36], [2200, 28], [2700, 38], [3200, 31], [3600, 40], [4000, 34]]
coach:
  wheel_diameter_m: 0.92
  wheel_diameter_error: 0.003
  channels:
    - {name: a1_left_z,  axle: 1, side: left,  axis: vertical, offset_from_gps_m: 1.25}
    - {name: a1_right_z, axle: 1, side: right, axis: vertical, offset_from_gps_m: 1.25}
    - {name: a2_left_z,  axle: 2, side: left,  axis: vertical, offset_from_gps_m: -1.25}
    - {name: a2_right_z, axle: 2, side: right, axis: vertical, offset_from_gps_m: -1.25}
crossings:
  - {id: B01, type: 54E1-1:9, position_m: 110.0, nose_side: left,  orientation: trailing, state: type1}
  - {id: B02, type: 54E1-1:9, position_m: 174.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: B03, type: 54E1-1:9, position_m: 238.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: B04, type: 54E1-1:9, position_m: 302.0, nose_side: left,  orientation: facing,   state: type2}
  - {id: B05, type: 54E1-1:9, position_m: 366.0, nose_side: right, orientation: trailing, state: type1}
  - {id: B06, type: 54E1-1:9, position_m: 430.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: B07, type: 54E1-1:9, position_m: 494.0, nose_side: right, orientation: trailing, state: type2}
  - {id: B08, type: 54E1-1:9, position_m: 558.0, nose_side: left,  orientation: facing,   state: type1}
  - {id: B09, type: 54E1-1:9, position_m: 622.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: B10, type: 54E1-1:9, position_m: 686.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: B11, type: 54E1-1:9, position_m: 750.0, nose_side: right, orientation: trailing, state: type2}
  - {id: B12, type: 54E1-1:9, position_m: 814.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: B13, type: 54E1-1:9, position_m: 878.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: B14, type: 54E1-1:9, position_m: 942.0, nose_side: left,  orientation: facing,   state: repaired}
  - {id: B15, type: 54E1-1:9, position_m: 1006.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: B16, type: 54E1-1:9, position_m: 1070.0, nose_side: left,  orientation: trailing, state: type1}
  - {id: B17, type: 54E1-1:9, position_m: 1134.0, nose_side: left,  orientation: trailing, state: repaired}
  - {id: B18, type: 54E1-1:9, position_m: 1198.0, nose_side: right, orientation: trailing, state: type1}
  - {id: B19, type: 54E1-1:9, position_m: 1262.0, nose_side: left,  orientation: facing,   state: type2}
  - {id: B20, type: 54E1-1:9, position_m: 1326.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: B21, type: 54E1-1:9, position_m: 1390.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: B22, type: 54E1-1:9, position_m: 1454.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: B23, type: 54E1-1:9, position_m: 1518.0, nose_side: left,  orientation: trailing, state: type2}
  - {id: B24, type: 54E1-1:9, position_m: 1582.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: B25, type: 54E1-1:9, position_m: 1646.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: B26, type: 54E1-1:9, position_m: 1710.0, nose_side: right, orientation: trailing, state: type2}
  - {id: B27, type: 54E1-1:9, position_m: 1774.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: B28, type: 54E1-1:9, position_m: 1838.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: B29, type: 54E1-1:9, position_m: 1902.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: B30, type: 54E1-1:9, position_m: 1966.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: B31, type: 54E1-1:9, position_m: 2030.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: B32, type: 54E1-1:9, position_m: 2094.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: B33, type: 54E1-1:9, position_m: 2158.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: B34, type: 54E1-1:9, position_m: 2222.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: B35, type: 54E1-1:9, position_m: 2286.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: B36, type: 54E1-1:9, position_m: 2350.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: B37, type: 54E1-1:9, position_m: 2414.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: B38, type: 54E1-1:9, position_m: 2478.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: B39, type: 54E1-1:9, position_m: 2542.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: B40, type: 54E1-1:9, position_m: 2606.0, nose_side: right, orientation: trailing, state: type1}
  - {id: B41, type: 54E1-1:9, position_m: 2670.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: B42, type: 54E1-1:9, position_m: 2734.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: B43, type: 54E1-1:9, position_m: 2798.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: B44, type: 54E1-1:9, position_m: 2862.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: B45, type: 54E1-1:9, position_m: 2926.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: B46, type: 54E1-1:9, position_m: 2990.0, nose_side: right, orientation: facing,   state: type2}
  - {id: B47, type: 54E1-1:9, position_m: 3054.0, nose_side: right, orientation: trailing, state: type1}
  - {id: B48, type: 54E1-1:9, position_m: 3118.0, nose_side: left,  orientation: facing,   state: repaired}
  - {id: B49, type: 54E1-1:9, position_m: 3182.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: B50, type: 54E1-1:9, position_m: 3246.0, nose_side: left,  orientation: facing,   state: nominal}
  - {id: B51, type: 54E1-1:9, position_m: 3310.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: B52, type: 54E1-1:9, position_m: 3374.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: B53, type: 54E1-1:9, position_m: 3438.0, nose_side: right, orientation: facing,   state: nominal}
  - {id: B54, type: 54E1-1:9, position_m: 3502.0, nose_side: left,  orientation: facing,   state: type1}
  - {id: B55, type: 54E1-1:9, position_m: 3566.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: B56, type: 54E1-1:9, position_m: 3630.0, nose_side: left,  orientation: facing,   state: type2}
  - {id: B57, type: 54E1-1:9, position_m: 3694.0, nose_side: left,  orientation: trailing, state: nominal}
  - {id: B58, type: 54E1-1:9, position_m: 3758.0, nose_side: right, orientation: trailing, state: repaired}
  - {id: B59, type: 54E1-1:9, position_m: 3822.0, nose_side: right, orientation: trailing, state: nominal}
  - {id: B60, type: 54E1-1:9, position_m: 3886.0, nose_side: right, orientation: facing,   state: nominal}
welds:
  spacing_m: 30.0
gps:
  rate_hz: 10.0
  sigma_m: 1.5
  correlation_s: 5.0
  outages: [[150.0, 40.0]]
tacho:
  rate_hz: 50.0
  pulses_per_revolution: 100

# Probe route K: the run starts at 3 m/s and stops after 28 m, with the front axle 0.3 m before a
# nose tip, for 30 s: a stand-still inside a window before the filter could initialise (it needs
# 40 m of travel; the scenario keeps crossings 4 m clear of the start); then 8 m/s over an R 300 m curve.
base: ../../config/bench_base.yaml
name: probe_start_in_window
seed: 62
route:
  points: [[52.32, 5.9], [52.32, 5.905879], [52.321538, 5.912784]]
  corner_radius_m: 300.0
  start_m: 0.0
  end_m: 880.0
  altitude_m: 2.0
speed:
  unit: m/s
  profile: [[0, 3.0], [40, 8.0]]
  decel_mps2: 0.8
  stops:
    - {at_m: 28.45, dwell_s: 30.0}
crossings:
  - {id: K1, position_m: 30.0,   nose_side: left,  orientation: facing,   state: nominal}
  - {id: K2, position_m: 250.0,  nose_side: right, orientation: trailing, state: type1}
  - {id: K3, position_m: 500.0,  nose_side: left,  orientation: facing,   state: nominal}
  - {id: K4, position_m: 700.0,  nose_side: right, orientation: trailing, state: nominal}
  - {id: K5, position_m: 850.0,  nose_side: left,  orientation: facing,   state: type2}

# sim_bridge_node parameters:  sim_bridge_node --ros-args --params-file bridge.yaml
# (a relative `scenario` path is relative to the working directory)
sim_bridge_node:
  ros__parameters:
    scenario: src/crossing_sim_bridge/config/scenario_demo.yaml
    rate: 1.0                  # x real time; 0.0 = fast (as fast as subscribers acknowledge)
    max_rate: 50.0             # fast mode cap, x real time; 0.0 = none
    ack_every_s: 2.0           # fast mode: back-pressure every this much simulated time [s]
    ack_timeout_s: 10.0
    wait_for_subscribers: 1    # matched subscriptions on each of the 4 topics before the first message; 0 = none
    wait_timeout_s: 60.0
    start_time_now: false      # true: stamps from the wall clock instead of the scenario start_time
    truth_path: ""             # e.g. /tmp/demo_truth.json
    register_path: ""          # e.g. /tmp/demo_register.csv
    geojson_path: ""
    cache_dir: ""              # "" = ~/.cache/aba-crossing/passages
    on_end: exit               # exit | idle
    aba_frame_id: aba
    gps_frame_id: gps
    tacho_frame_id: tacho

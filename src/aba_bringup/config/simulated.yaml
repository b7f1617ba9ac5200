# Bring-up profile "simulated": the simulation bridge instead of the acquisition nodes, then the
# onboard chain and the recorder. Standard ROS 2 parameter format: every node of the profile can
# also be started alone with `--ros-args --params-file simulated.yaml`.
#   aba-bringup src/aba_bringup/config/simulated.yaml      (from the repository root)
# Relative paths are relative to the working directory. `make demo` writes a copy with its own
# output paths (out/demo/) and run id.
aba_bringup:
  ros__parameters:
    nodes: [aba_record, localizer_node, detector_node, sim_bridge_node]
    executables: [aba-record, localizer_node, detector_node, sim_bridge_node]
    finite_nodes: [sim_bridge_node]       # the run ends with the scenario
    stop_order: [sim_bridge_node, localizer_node, detector_node, aba_record]   # sources first: the chain drains
    ready_timeout_s: 60.0
    finish_grace_s: 8.0                   # let the last passages through the chain

sim_bridge_node:
  ros__parameters:
    scenario: src/crossing_sim_bridge/config/scenario_demo_repaired.yaml
    rate: 1.0                             # x real time
    wait_for_subscribers: 2               # localizer and recorder on each topic before the first message
    wait_timeout_s: 120.0
    truth_path: out/simulated/truth.json
    register_path: ''                     # the localizer reads the register given below
    on_end: exit

localizer_node:
  ros__parameters:
    register_path: out/simulated/register.csv   # crossing-sim route SCENARIO --register ... writes it
    run_id: simulated
    wait_for_subscribers: 2               # detector and recorder on crossings/passage: none missed

detector_node:
  ros__parameters:
    calibration_file: out/simulated/calibration.yaml
    db_path: out/simulated/crossing_health.sqlite
    run_id: ''                            # the localizer's run id
    wait_for_subscribers: 1               # the recorder on crossings/assessment

aba_record:
  ros__parameters:
    output: out/simulated/run
    coach: simulated-coach
    run_id: simulated

# Bring-up profile "coach": the measurement coach's real sources (NI 9234 IEPE modules, a NMEA
# receiver on a serial port, a tachometer pulse line on a GPIO), the onboard chain and the
# recorder. Standard ROS 2 parameter format; every node reads its own section.
#   aba-bringup coach.yaml --log-dir /var/log/aba
#   sudo aba-service install /etc/aba/coach.yaml --user aba       (start at boot, systemd)
# Copy this file and adapt channels, ports and paths to the coach (see docs of each node).
aba_bringup:
  ros__parameters:
    nodes: [aba_record, accelerometer_node, gps_node, tacho_node, localizer_node, detector_node, aba_aggregator,
            aba_status]
    executables: [aba-record, accelerometer_node, gps_node, tacho_node, localizer_node, detector_node, aba-aggregator,
                  aba-status]
    finite_nodes: []
    stop_order: [accelerometer_node, gps_node, tacho_node, localizer_node, detector_node, aba_record, aba_aggregator,
                 aba_status]   # sources first; the operator's page last
    ready_timeout_s: 30.0
    respawn: [aba_record, accelerometer_node, gps_node, tacho_node, localizer_node, detector_node, aba_aggregator,
              aba_status]
    respawn_delay_s: 1.0                  # doubled per quick death, up to respawn_max_delay_s
    respawn_max_delay_s: 30.0
    respawn_max: 5                        # then the run ends (under systemd: the service restarts)
    # required: every node (default): one that is down for good ends the run

accelerometer_node:
  ros__parameters:
    source: nidaqmx
    sample_rate_hz: 25600.0
    block_samples: 1280
    channel_names: [a1_left_z, a1_right_z, a2_left_z, a2_right_z]
    channel_axles: [1, 1, 2, 2]
    channel_sides: [left, right, left, right]
    channel_axes: [vertical, vertical, vertical, vertical]
    channel_offsets_from_gps_m: [1.25, 1.25, -1.25, -1.25]
    channel_ranges_mps2: [500.0, 500.0, 500.0, 500.0]
    daq_physical_channels: [cDAQ1Mod1/ai0, cDAQ1Mod1/ai1, cDAQ1Mod1/ai2, cDAQ1Mod1/ai3]
    daq_sensitivities_mv_per_g: [10.0, 10.0, 10.0, 10.0]

gps_node:
  ros__parameters:
    port: /dev/ttyUSB0
    baud: 4800
    frame_id: gps

tacho_node:
  ros__parameters:
    source: gpiod
    pulses_per_revolution: 100
    wheel_diameter_m: 0.92
    gpio_chip: /dev/gpiochip0
    gpio_line_a: 17

localizer_node:
  ros__parameters:
    register_path: /etc/aba/crossings.csv
    run_id: ''
    wait_for_subscribers: 2        # detector and recorder: no passage published before they listen

detector_node:
  ros__parameters:
    calibration_file: /etc/aba/calibration.yaml
    db_path: /var/lib/aba/crossing_health.sqlite
    wait_for_subscribers: 2        # the recorder and the operator's page

aba_record:
  ros__parameters:
    output: ''                            # aba_<UTC time> in the working directory
    coach: coach-1
    split_duration_s: 600.0
    min_free_disk_mb: 2000.0
    retention_min_free_mb: 10000.0         # old runs' raw data goes before the disk fills (docs/recording.md)

aba_aggregator:                           # one coach status on /diagnostics_agg (docs/operator.md)
  ros__parameters:
    expected_nodes: [aba_record, accelerometer_node, gps_node, tacho_node, localizer_node, detector_node]

aba_status:                               # the operator's page: http://127.0.0.1:8080/
  ros__parameters:
    bind: 127.0.0.1
    port: 8080

# accelerometer_node parameters (ros2 run ... --ros-args --params-file accelerometer.yaml)
# Thesis 4.2.1: accelerometers on the axle boxes of one bogie, 25.6 kHz.
accelerometer_node:
  ros__parameters:
    source: simulated            # simulated | file | nidaqmx
    sample_rate_hz: 25600.0
    block_samples: 1280          # 50 ms per block
    frame_id: aba
    topic: aba/raw
    # one entry per channel, in the order of the data (axle 1 = front axle, sides seen forward)
    channel_names: [a1_left_z, a1_right_z, a2_left_z, a2_right_z, a1_left_x, a1_right_x, a2_left_x, a2_right_x]
    channel_axles: [1, 1, 2, 2, 1, 1, 2, 2]
    channel_sides: [left, right, left, right, left, right, left, right]
    channel_axes: [vertical, vertical, vertical, vertical, longitudinal, longitudinal, longitudinal, longitudinal]
    channel_offsets_from_gps_m: [1.25, 1.25, -1.25, -1.25, 1.25, 1.25, -1.25, -1.25]
    channel_ranges_mps2: [500.0, 500.0, 500.0, 500.0, 500.0, 500.0, 500.0, 500.0]
    max_backlog_s: 2.0
    # simulated source: plain-track vibration at a speed profile
    sim_seed: 1
    sim_profile_times_s: [0.0, 20.0, 80.0, 100.0]
    sim_profile_speeds_mps: [0.0, 21.0, 21.0, 0.0]
    sim_profile_loop: true
    sim_rms_at_ref_mps2: 15.0
    sim_ref_speed_mps: 21.0
    # file source: WAV / NPY / CSV, (n_samples, n_channels)
    file_path: ''
    file_scale: 1.0
    file_loop: false
    # nidaqmx source: NI 9234 IEPE modules
    daq_physical_channels: [cDAQ1Mod1/ai0, cDAQ1Mod1/ai1, cDAQ1Mod1/ai2, cDAQ1Mod1/ai3,
                            cDAQ1Mod2/ai0, cDAQ1Mod2/ai1, cDAQ1Mod2/ai2, cDAQ1Mod2/ai3]
    daq_sensitivities_mv_per_g: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0]
    daq_excitation_current_a: 0.002
    daq_buffer_s: 10.0
    restart_backoff_s: 1.0

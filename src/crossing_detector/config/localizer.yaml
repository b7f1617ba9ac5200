# localizer_node parameters (docs/localizer.md). Types are strict: keep the decimal points.
# Start: localizer_node --ros-args --params-file localizer.yaml -p register_path:=crossings.csv
localizer_node:
  ros__parameters:
    # register_path: crossings.csv  # required: the crossing register (.csv or .geojson); give it with -p
    outage_warn_s: 5.0             # GPS outage length reported as WARN [s]
    wait_for_subscribers: 0        # hold the passages until this many subscriptions matched
    wait_timeout_s: 30.0           # ... then publish anyway [s]
    window_before_m: 1.0
    window_after_m: 2.0
    impact_offset_facing_m: 0.25
    impact_offset_trailing_m: -0.25
    search_sigmas: 4.0
    min_search_m: 0.3
    max_search_m: 6.0
    position_sigma_limit_m: 2.0
    lateral_tolerance_m: 5.0
    max_heading_error_deg: 30.0
    rearm_m: 30.0
    buffer_s: 10.0
    standstill_keep_s: 0.5         # at a stand-still the ABA ring keeps this much at each end [s]
    wait_for_aba_s: 2.0
    tacho_timeout_s: 1.0
    stream_silence_s: 10.0
    min_impact_contrast: 25.0
    impact_feedback: true
    impact_feedback_sigma_m: 0.1
    feedback_agreement_m: 0.3
    run_id: ''
    fusion:
      odometer_noise_m_per_sqrt_m: 0.005
      gps_odometer_noise_m_per_sqrt_m: 0.05
      lateral_noise_m_per_sqrt_m: 0.02
      heading_noise_rad_per_sqrt_m: 0.001
      curvature_sigma_per_m: 0.002
      curvature_length_m: 150.0
      min_curve_radius_m: 150.0
      scale_noise_per_sqrt_m: 2.0e-06
      initial_scale_sigma: 0.02
      default_fix_sigma_m: 5.0
      min_fix_sigma_m: 0.3
      fix_error_correlation_s: 5.0
      fix_white_fraction: 0.25
      course_sigma_mps: 0.2
      min_course_speed_mps: 2.0
      use_gps_speed: true
      init_baseline_m: 40.0
      gate_probability: 0.999
      max_consecutive_rejects: 20
      step_gate_factor: 2.0
      max_gps_jump_s: 300.0
      course_reset_count: 10
      trust_after_fixes: 10
      landmark_lateral_sigma_m: 2.0
      history_size: 4096

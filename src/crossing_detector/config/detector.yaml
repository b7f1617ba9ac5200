# detector_node parameters (use with: detector_node --ros-args --params-file detector.yaml).
# Defaults are the thesis values (5.3.2, 5.3.3). Types are strict: keep the decimal points.
detector_node:
  ros__parameters:
    calibration_file: ''                 # crossing-calibrate output; empty: every crossing "not calibrated"
    band1_hz: [230.0, 350.0]             # SAWP band 1 [Hz]
    band2_hz: [460.0, 650.0]             # SAWP band 2 [Hz]
    dj: 0.08333333333333333              # scale step, 1/12 octave
    type1_band1_threshold: 1.0           # type 1: SAWP[band1] >= 1 ...
    type1_band2_threshold: 0.6           # ... and SAWP[band2] >= 0.6 at the impact
    type2_band2_threshold: 0.3           # type 2: more than one position with SAWP[band2] >= 0.3
    type2_min_separation_s: 0.006        # band-2 peaks closer than this are one position [s]
    type2_min_prominence_ratio: 0.5
    error_severity: 2.0                  # detection severity >= this: ERROR, else WARN
    db_path: 'crossing_health.sqlite'    # health history (SQLite); empty: none
    run_id: ''                           # empty: the run id the localizer put in each passage
    diagnostics_period_s: 1.0
    warn_latency_s: 1.0
    wait_for_subscribers: 0              # hold the assessments until this many subscriptions matched
    wait_timeout_s: 30.0                 # ... then publish anyway [s]

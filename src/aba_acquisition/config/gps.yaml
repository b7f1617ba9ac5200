# gps_node parameters (nmea_navsat_driver conventions for port/baud/frame_id/time_ref_source)
gps_node:
  ros__parameters:
    port: /dev/ttyUSB0
    baud: 4800
    frame_id: gps
    time_ref_source: gps
    uere_m: 4.0                  # covariance from HDOP x UERE when the receiver sends no GST
    stamp_source: receive        # receive | gps
    reopen_backoff_initial_s: 0.5
    reopen_backoff_max_s: 10.0
    poll_period_s: 0.01
    fix_timeout_s: 3.0
    expected_rate_hz: 1.0

rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  relative_file_paths:
  - sample_synthetic_0.mcap
  duration:
    nanoseconds: 5845897959
  starting_time:
    nanoseconds_since_epoch: 1797352365985964255
  message_count: 406
  topics_with_message_count:
  - topic_metadata:
      name: /aba/raw
      type: aba_msgs/msg/AbaBlock
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_all
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 2147483647
          nsec: 4294967295
        lifespan:
          sec: 2147483647
          nsec: 4294967295
        liveliness: automatic
        liveliness_lease_duration:
          sec: 2147483647
          nsec: 4294967295
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_2df69a55906c32959b0dea481e8f0b4ca11b861b312800474ea0b03f9dba04c5
    message_count: 100
  - topic_metadata:
      name: /tacho
      type: aba_msgs/msg/Tacho
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_all
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 2147483647
          nsec: 4294967295
        lifespan:
          sec: 2147483647
          nsec: 4294967295
        liveliness: automatic
        liveliness_lease_duration:
          sec: 2147483647
          nsec: 4294967295
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_f90f490382dea407adf402ce63d17a92091acbcc86f377a6b78b0904352448af
    message_count: 250
  - topic_metadata:
      name: /gps/fix
      type: sensor_msgs/msg/NavSatFix
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_all
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 2147483647
          nsec: 4294967295
        lifespan:
          sec: 2147483647
          nsec: 4294967295
        liveliness: automatic
        liveliness_lease_duration:
          sec: 2147483647
          nsec: 4294967295
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_62223ab3fe210a15976021da7afddc9e200dc9ec75231c1b6a557fc598a65404
    message_count: 50
  - topic_metadata:
      name: /diagnostics
      type: diagnostic_msgs/msg/DiagnosticArray
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: volatile
        deadline:
          sec: 2147483647
          nsec: 4294967295
        lifespan:
          sec: 2147483647
          nsec: 4294967295
        liveliness: automatic
        liveliness_lease_duration:
          sec: 2147483647
          nsec: 4294967295
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
    message_count: 6
  compression_format: ''
  compression_mode: ''
  files:
  - path: sample_synthetic_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1797352365985964255
    duration:
      nanoseconds: 5845897959
    message_count: 406
  custom_data:
    coach: synthetic
    run_id: sample_synthetic
    date: '2026-12-15T16:32:45+00:00'
    software_version: 0.1.0+gfdd2339438
    host: vm
    parameters: '{"block_chunk_size_kb": 256, "chunk_size_kb": 1024, "coach": "synthetic",
      "compression": "zstd", "flush_interval_s": 2.0, "max_queue_mb": 64.0, "min_free_disk_mb":
      500.0, "output": "/work/main/bags/sample_synthetic", "retention_max_days": 0.0,
      "retention_max_gb": 0.0, "retention_min_free_mb": 0.0, "run_id": "sample_synthetic",
      "split_duration_s": 0.0, "split_size_mb": 0.0, "topics": ["aba/raw", "tacho",
      "gps/fix", "/diagnostics"]}'
    recorder: aba-record
    params_files: '[]'
    clock_check: '{"level": "STALE", "offset_s": null, "max_abs_offset_s": 0.0, "samples":
      0, "warn_s": 0.05, "error_s": 1.0}'
  ros_distro: jazzy

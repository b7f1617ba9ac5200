rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  relative_file_paths:
  - sample_synthetic_0.mcap
  duration:
    nanoseconds: 5867216383
  starting_time:
    nanoseconds_since_epoch: 1797186802156205147
  message_count: 406
  topics_with_message_count:
  - topic_metadata:
      name: /aba/raw
      type: aba_msgs/msg/AbaBlock
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 200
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
      - history: keep_last
        depth: 200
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
      - history: keep_last
        depth: 200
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
  relative_file_paths_chunk_compression: zstd
  files:
  - path: sample_synthetic_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1797186802156205147
    duration:
      nanoseconds: 5867216383
    message_count: 406
  custom_data:
    coach: synthetic
    run_id: sample_synthetic
    date: '2026-12-13T18:33:22+00:00'
    software_version: 0.1.0+g4a2281a196
    host: vm
    parameters: '{"chunk_size_kb": 1024, "coach": "synthetic", "compression": "zstd",
      "flush_interval_s": 2.0, "max_queue_mb": 64.0, "min_free_disk_mb": 500.0, "output":
      "/work/main/bags/sample_synthetic", "run_id": "sample_synthetic", "split_duration_s":
      0.0, "split_size_mb": 0.0, "topics": ["aba/raw", "tacho", "gps/fix", "/diagnostics"]}'
    recorder: aba-record
  ros_distro: jazzy

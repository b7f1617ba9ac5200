rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  relative_file_paths:
  - sample_short_assessed_0.mcap
  duration:
    nanoseconds: 17960859376
  starting_time:
    nanoseconds_since_epoch: 1772359208367070312
  message_count: 12
  topics_with_message_count:
  - topic_metadata:
      name: /crossings/passage
      type: aba_msgs/msg/CrossingPassage
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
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
      type_description_hash: RIHS01_92f1ba175335ba08da72c800f2428d0e62aaf18f14a13abda0ab3664b33b9fa9
    message_count: 6
  - topic_metadata:
      name: /crossings/assessment
      type: aba_msgs/msg/CrossingAssessment
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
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
      type_description_hash: RIHS01_b4ca7c2610cfe3dd2b188af63d5aab986427c6ef0e8d237a574e79f02ce3d80a
    message_count: 6
  compression_format: ''
  compression_mode: ''
  files:
  - path: sample_short_assessed_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1772359208367070312
    duration:
      nanoseconds: 17960859376
    message_count: 12
  custom_data:
    coach: ''
    run_id: sample-short
    date: '2026-12-13T19:25:54+00:00'
    software_version: 0.1.0+g192ec49c8d
    host: vm
    parameters: '{"inputs": ["/tmp/sb/raw"], "tool": "crossing-batch"}'
  ros_distro: jazzy

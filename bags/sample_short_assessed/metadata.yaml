rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  relative_file_paths:
  - sample_short_assessed_0.mcap
  duration:
    nanoseconds: 17961093750
  starting_time:
    nanoseconds_since_epoch: 1772359208366093750
  message_count: 12
  topics_with_message_count:
  - topic_metadata:
      name: /crossings/passage
      type: aba_msgs/msg/CrossingPassage
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 500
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
      type_description_hash: RIHS01_a2712b76a51b680be9bee7fe71b24047ca14b1e1788d46f1121fea95ea357143
    message_count: 6
  - topic_metadata:
      name: /crossings/assessment
      type: aba_msgs/msg/CrossingAssessment
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 500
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
      type_description_hash: RIHS01_b63d1d2722083ca36847076d53f29d683c085681beb7f021def9eee7e6cb235c
    message_count: 6
  compression_format: ''
  compression_mode: ''
  files:
  - path: sample_short_assessed_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1772359208366093750
    duration:
      nanoseconds: 17961093750
    message_count: 12
  custom_data:
    coach: ''
    run_id: sample-short
    date: '2026-12-15T16:32:14+00:00'
    software_version: 0.1.0+g3903a3cbfa
    host: vm
    parameters: '{"inputs": ["raw"], "tool": "crossing-batch"}'
  ros_distro: jazzy

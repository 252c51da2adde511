rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 12233333211
  starting_time:
    nanoseconds_since_epoch: 1233333321
  message_count: 736
  topics_with_message_count:
  - topic_metadata:
      name: /joint_states
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 369
  - topic_metadata:
      name: /lvs/binocular
      type: lvs_interfaces/msg/BinocularState
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_0d5322a200ef433bbfd3634774b04a58973760bc4c3b4d2dc5af0c0782d07ba8
    message_count: 367
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - b2_0.mcap
  files:
  - path: b2_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1233333321
    duration:
      nanoseconds: 12233333211
    message_count: 736
  custom_data: ~
  ros_distro: jazzy

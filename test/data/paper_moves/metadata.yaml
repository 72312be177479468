rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  relative_file_paths:
  - paper_moves_0.mcap
  - paper_moves_1.mcap
  - paper_moves_2.mcap
  - paper_moves_3.mcap
  - paper_moves_4.mcap
  - paper_moves_5.mcap
  - paper_moves_6.mcap
  - paper_moves_7.mcap
  - paper_moves_8.mcap
  - paper_moves_9.mcap
  - paper_moves_10.mcap
  - paper_moves_11.mcap
  - paper_moves_12.mcap
  - paper_moves_13.mcap
  - paper_moves_14.mcap
  - paper_moves_15.mcap
  - paper_moves_16.mcap
  duration:
    nanoseconds: 19221092294
  starting_time:
    nanoseconds_since_epoch: 1797184945334769245
  message_count: 25879
  topics_with_message_count:
  - topic_metadata:
      name: /shaper/setpoint
      type: trajectory_msgs/msg/JointTrajectory
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_179b33eba59d676f6d967ac71fe35e7ca2f64b2f3928f4a018cec115e213796e
    message_count: 5521
  - topic_metadata:
      name: /shaper/plan
      type: trajectory_msgs/msg/JointTrajectory
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_179b33eba59d676f6d967ac71fe35e7ca2f64b2f3928f4a018cec115e213796e
    message_count: 3
  - topic_metadata:
      name: /shaper/move
      type: std_msgs/msg/String
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
    message_count: 3
  - topic_metadata:
      name: /axis/joint_states
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 6953
  - topic_metadata:
      name: /axis/true_state
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 6952
  - topic_metadata:
      name: /controller/commands
      type: std_msgs/msg/Float64MultiArray
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f
    message_count: 6373
  - topic_metadata:
      name: /diagnostics
      type: diagnostic_msgs/msg/DiagnosticArray
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
    message_count: 74
  compression_format: ''
  compression_mode: ''
  files:
  - path: paper_moves_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184945334769245
    duration:
      nanoseconds: 1005332987
    message_count: 760
  - path: paper_moves_1.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184946374344268
    duration:
      nanoseconds: 1002348503
    message_count: 836
  - path: paper_moves_2.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184947406605080
    duration:
      nanoseconds: 1000733451
    message_count: 1295
  - path: paper_moves_3.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184948667323270
    duration:
      nanoseconds: 1009952863
    message_count: 1957
  - path: paper_moves_4.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184949815257800
    duration:
      nanoseconds: 1000734462
    message_count: 1807
  - path: paper_moves_5.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184951062050613
    duration:
      nanoseconds: 1040326181
    message_count: 1527
  - path: paper_moves_6.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184952404797882
    duration:
      nanoseconds: 1001191473
    message_count: 2822
  - path: paper_moves_7.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184953538298060
    duration:
      nanoseconds: 1004124953
    message_count: 1964
  - path: paper_moves_8.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184954683811514
    duration:
      nanoseconds: 1003410118
    message_count: 1776
  - path: paper_moves_9.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184955810676036
    duration:
      nanoseconds: 1005545237
    message_count: 1408
  - path: paper_moves_10.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184956928909663
    duration:
      nanoseconds: 1000983801
    message_count: 1606
  - path: paper_moves_11.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184957961419362
    duration:
      nanoseconds: 1000964469
    message_count: 1640
  - path: paper_moves_12.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184959003358187
    duration:
      nanoseconds: 1001595139
    message_count: 1111
  - path: paper_moves_13.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184960193823622
    duration:
      nanoseconds: 1004796822
    message_count: 1291
  - path: paper_moves_14.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184961346889722
    duration:
      nanoseconds: 1118642287
    message_count: 960
  - path: paper_moves_15.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184963135466507
    duration:
      nanoseconds: 1003551982
    message_count: 2613
  - path: paper_moves_16.mcap
    starting_time:
      nanoseconds_since_epoch: 1797184964305980121
    duration:
      nanoseconds: 249881418
    message_count: 506
  custom_data:
    recorder: swingfree_ros recorder_node
  ros_distro: jazzy

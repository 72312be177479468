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
  duration:
    nanoseconds: 16235571249
  starting_time:
    nanoseconds_since_epoch: 1797185705348839155
  message_count: 32450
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
    message_count: 8070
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
    message_count: 8102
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
    message_count: 8101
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
    message_count: 8107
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
    message_count: 64
  compression_format: ''
  compression_mode: ''
  files:
  - path: paper_moves_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185705348839155
    duration:
      nanoseconds: 1003989200
    message_count: 2010
  - path: paper_moves_1.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185706352866261
    duration:
      nanoseconds: 1029510499
    message_count: 2058
  - path: paper_moves_2.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185707382412256
    duration:
      nanoseconds: 1042380868
    message_count: 2086
  - path: paper_moves_3.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185708424832154
    duration:
      nanoseconds: 1034079494
    message_count: 2065
  - path: paper_moves_4.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185709458952202
    duration:
      nanoseconds: 1049469466
    message_count: 2085
  - path: paper_moves_5.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185710508458841
    duration:
      nanoseconds: 1035899185
    message_count: 2062
  - path: paper_moves_6.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185711544394192
    duration:
      nanoseconds: 1041993840
    message_count: 2087
  - path: paper_moves_7.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185712586426282
    duration:
      nanoseconds: 1035971000
    message_count: 2078
  - path: paper_moves_8.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185713622435685
    duration:
      nanoseconds: 1034411714
    message_count: 2067
  - path: paper_moves_9.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185714657009228
    duration:
      nanoseconds: 1031844788
    message_count: 2066
  - path: paper_moves_10.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185715688892434
    duration:
      nanoseconds: 1055867811
    message_count: 2111
  - path: paper_moves_11.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185716744798759
    duration:
      nanoseconds: 1045503455
    message_count: 2096
  - path: paper_moves_12.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185717790337002
    duration:
      nanoseconds: 1036515637
    message_count: 2076
  - path: paper_moves_13.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185718826997640
    duration:
      nanoseconds: 1031442218
    message_count: 2066
  - path: paper_moves_14.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185719858547490
    duration:
      nanoseconds: 1031849183
    message_count: 2050
  - path: paper_moves_15.mcap
    starting_time:
      nanoseconds_since_epoch: 1797185720890433099
    duration:
      nanoseconds: 693977305
    message_count: 1387
  custom_data:
    recorder: swingfree_ros recorder_node
  ros_distro: jazzy

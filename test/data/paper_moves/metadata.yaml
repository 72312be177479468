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
    nanoseconds: 17264966985
  starting_time:
    nanoseconds_since_epoch: 1797498656623284375
  message_count: 36087
  topics_with_message_count:
  - topic_metadata:
      name: /setpoint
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
    message_count: 8191
  - topic_metadata:
      name: /joint_states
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
    message_count: 8640
  - topic_metadata:
      name: /valve_command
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
    message_count: 8642
  - topic_metadata:
      name: /shaper_node/plan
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
      name: /shaper_node/move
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
      name: /shaper_node/state
      type: diagnostic_msgs/msg/DiagnosticStatus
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
      type_description_hash: RIHS01_b0e3e692ea2d54a8af2f4ef1930e81556a2db55216b771f8a7d2724ed47bf0e4
    message_count: 164
  - topic_metadata:
      name: /axis_sim_node/true_state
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
    message_count: 8640
  - topic_metadata:
      name: /axis_sim_node/pressure_a
      type: sensor_msgs/msg/FluidPressure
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
      type_description_hash: RIHS01_22dfb2b145a0bd5a31a1ac3882a1b32148b51d9b2f3bab250290d66f3595bc32
    message_count: 867
  - topic_metadata:
      name: /axis_sim_node/pressure_b
      type: sensor_msgs/msg/FluidPressure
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
      type_description_hash: RIHS01_22dfb2b145a0bd5a31a1ac3882a1b32148b51d9b2f3bab250290d66f3595bc32
    message_count: 867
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
    message_count: 70
  compression_format: ''
  compression_mode: ''
  files:
  - path: paper_moves_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498656623284375
    duration:
      nanoseconds: 1005122489
    message_count: 1706
  - path: paper_moves_1.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498657620279127
    duration:
      nanoseconds: 1028171746
    message_count: 2163
  - path: paper_moves_2.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498658650368511
    duration:
      nanoseconds: 1029870192
    message_count: 2181
  - path: paper_moves_3.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498659680219967
    duration:
      nanoseconds: 1038274548
    message_count: 2196
  - path: paper_moves_4.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498660718460631
    duration:
      nanoseconds: 1040595351
    message_count: 2197
  - path: paper_moves_5.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498661759021507
    duration:
      nanoseconds: 1039523961
    message_count: 2198
  - path: paper_moves_6.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498662798512667
    duration:
      nanoseconds: 1031709722
    message_count: 2181
  - path: paper_moves_7.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498663830200779
    duration:
      nanoseconds: 1018183028
    message_count: 2155
  - path: paper_moves_8.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498664848361095
    duration:
      nanoseconds: 1031896152
    message_count: 2180
  - path: paper_moves_9.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498665880227511
    duration:
      nanoseconds: 1028096585
    message_count: 2172
  - path: paper_moves_10.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498666908304179
    duration:
      nanoseconds: 1021916422
    message_count: 2160
  - path: paper_moves_11.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498667928601894
    duration:
      nanoseconds: 1021574350
    message_count: 2159
  - path: paper_moves_12.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498668950158351
    duration:
      nanoseconds: 1029965150
    message_count: 2175
  - path: paper_moves_13.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498669980111178
    duration:
      nanoseconds: 1018268048
    message_count: 2155
  - path: paper_moves_14.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498671000126083
    duration:
      nanoseconds: 1028325794
    message_count: 2175
  - path: paper_moves_15.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498672028405881
    duration:
      nanoseconds: 1029865663
    message_count: 2180
  - path: paper_moves_16.mcap
    starting_time:
      nanoseconds_since_epoch: 1797498673060236300
    duration:
      nanoseconds: 828015060
    message_count: 1754
  custom_data:
    recorder: swingfree_ros recorder_node
    namespace: /
  ros_distro: jazzy

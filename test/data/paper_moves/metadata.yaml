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
  - paper_moves_17.mcap
  - paper_moves_18.mcap
  - paper_moves_19.mcap
  - paper_moves_20.mcap
  - paper_moves_21.mcap
  - paper_moves_22.mcap
  - paper_moves_23.mcap
  - paper_moves_24.mcap
  duration:
    nanoseconds: 25253784585
  starting_time:
    nanoseconds_since_epoch: 1797497777274575203
  message_count: 52662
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
    message_count: 11936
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
    message_count: 12629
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
    message_count: 12596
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
    message_count: 240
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
    message_count: 12630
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
    message_count: 1263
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
    message_count: 1263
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
    message_count: 99
  compression_format: ''
  compression_mode: ''
  files:
  - path: paper_moves_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497777274575203
    duration:
      nanoseconds: 994542462
    message_count: 1589
  - path: paper_moves_1.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497778269139876
    duration:
      nanoseconds: 1040130339
    message_count: 2006
  - path: paper_moves_2.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497779308387669
    duration:
      nanoseconds: 1030888332
    message_count: 2177
  - path: paper_moves_3.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497780338650037
    duration:
      nanoseconds: 1030816086
    message_count: 2180
  - path: paper_moves_4.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497781368931260
    duration:
      nanoseconds: 1060380585
    message_count: 2242
  - path: paper_moves_5.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497782428508177
    duration:
      nanoseconds: 1050779185
    message_count: 2218
  - path: paper_moves_6.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497783478583010
    duration:
      nanoseconds: 1050750431
    message_count: 2221
  - path: paper_moves_7.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497784528964068
    duration:
      nanoseconds: 1060460465
    message_count: 2244
  - path: paper_moves_8.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497785591134801
    duration:
      nanoseconds: 1058344045
    message_count: 2239
  - path: paper_moves_9.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497786649019835
    duration:
      nanoseconds: 1050338437
    message_count: 2218
  - path: paper_moves_10.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497787698775339
    duration:
      nanoseconds: 1060504888
    message_count: 2241
  - path: paper_moves_11.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497788758774218
    duration:
      nanoseconds: 1060517893
    message_count: 2240
  - path: paper_moves_12.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497789818707314
    duration:
      nanoseconds: 1040612192
    message_count: 2198
  - path: paper_moves_13.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497790858594586
    duration:
      nanoseconds: 1040817819
    message_count: 2199
  - path: paper_moves_14.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497791898693636
    duration:
      nanoseconds: 1050565133
    message_count: 2220
  - path: paper_moves_15.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497792948498192
    duration:
      nanoseconds: 1040708413
    message_count: 2198
  - path: paper_moves_16.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497793988464523
    duration:
      nanoseconds: 1040784305
    message_count: 2175
  - path: paper_moves_17.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497795028570346
    duration:
      nanoseconds: 1040673477
    message_count: 2198
  - path: paper_moves_18.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497796068732634
    duration:
      nanoseconds: 1040503639
    message_count: 2199
  - path: paper_moves_19.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497797108474153
    duration:
      nanoseconds: 1030812740
    message_count: 2177
  - path: paper_moves_20.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497798138621806
    duration:
      nanoseconds: 1050656905
    message_count: 2220
  - path: paper_moves_21.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497799188715234
    duration:
      nanoseconds: 1048578475
    message_count: 2207
  - path: paper_moves_22.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497800228922566
    duration:
      nanoseconds: 1050342636
    message_count: 2213
  - path: paper_moves_23.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497801278458980
    duration:
      nanoseconds: 1060758914
    message_count: 2238
  - path: paper_moves_24.mcap
    starting_time:
      nanoseconds_since_epoch: 1797497802338663474
    duration:
      nanoseconds: 189696314
    message_count: 405
  custom_data:
    recorder: swingfree_ros recorder_node
    namespace: /
  ros_distro: jazzy

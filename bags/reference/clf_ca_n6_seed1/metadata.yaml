rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    swarm_clf.bag_format: '1'
    swarm_clf.run: '{"arena":[3.2,2.0],"delta_star":4.833333333333333,"duration":40.0,"explicit_initial_poses":false,"num_robots":6,"parameters":{"T":0.033,"d_bar":0.1595,"d_iw":0.105,"d_min":0.1155,"integrator":"exact","r":0.055,"v_l0":0.2,"v_l1":-0.14,"v_r0":-0.2,"v_r1":-0.2},"recorder":"metrics_node","robot_prefix":"robot","seed":1,"strategy":"clf_ca","target":null,"timing":"lockstep"}'
  duration:
    nanoseconds: 39996000000
  files:
  - duration:
      nanoseconds: 39996000000
    message_count: 16984
    path: clf_ca_n6_seed1.mcap
    starting_time:
      nanoseconds_since_epoch: 0
  message_count: 16984
  relative_file_paths:
  - clf_ca_n6_seed1.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 1
    topic_metadata:
      name: /swarm/run_info
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/String
      type_description_hash: 
        RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
  - message_count: 1213
    topic_metadata:
      name: /swarm/metrics
      offered_qos_profiles: []
      serialization_format: cdr
      type: swarm_interfaces/msg/SwarmMetrics
      type_description_hash: 
        RIHS01_02af506605fcf471702311d004df68f2d62df6796a7bd3851a72c72cd1060a93
  - message_count: 1213
    topic_metadata:
      name: /robot_0/pose
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 1213
    topic_metadata:
      name: /robot_0/mode
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Bool
      type_description_hash: 
        RIHS01_feb91e995ff9ebd09c0cb3d2aed18b11077585839fb5db80193b62d74528f6c9
  - message_count: 1213
    topic_metadata:
      name: /robot_1/pose
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 1213
    topic_metadata:
      name: /robot_1/mode
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Bool
      type_description_hash: 
        RIHS01_feb91e995ff9ebd09c0cb3d2aed18b11077585839fb5db80193b62d74528f6c9
  - message_count: 1213
    topic_metadata:
      name: /robot_2/pose
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 1213
    topic_metadata:
      name: /robot_2/mode
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Bool
      type_description_hash: 
        RIHS01_feb91e995ff9ebd09c0cb3d2aed18b11077585839fb5db80193b62d74528f6c9
  - message_count: 1213
    topic_metadata:
      name: /robot_3/pose
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 1213
    topic_metadata:
      name: /robot_3/mode
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Bool
      type_description_hash: 
        RIHS01_feb91e995ff9ebd09c0cb3d2aed18b11077585839fb5db80193b62d74528f6c9
  - message_count: 1213
    topic_metadata:
      name: /robot_4/pose
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 1213
    topic_metadata:
      name: /robot_4/mode
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Bool
      type_description_hash: 
        RIHS01_feb91e995ff9ebd09c0cb3d2aed18b11077585839fb5db80193b62d74528f6c9
  - message_count: 1213
    topic_metadata:
      name: /robot_5/pose
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 1213
    topic_metadata:
      name: /robot_5/mode
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Bool
      type_description_hash: 
        RIHS01_feb91e995ff9ebd09c0cb3d2aed18b11077585839fb5db80193b62d74528f6c9
  - message_count: 1213
    topic_metadata:
      name: /swarm/switching_string
      offered_qos_profiles: []
      serialization_format: cdr
      type: swarm_interfaces/msg/SwitchingString
      type_description_hash: 
        RIHS01_60bb5f4ae424ace687e04048e78d300f58a74bb513936052629fcf7483bd446a
  - message_count: 1
    topic_metadata:
      name: /swarm/simulator_info
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/String
      type_description_hash: 
        RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
  version: 9

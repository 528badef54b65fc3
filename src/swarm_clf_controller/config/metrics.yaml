# Parameters of metrics_node. Use with:
#   ros2 run swarm_clf_controller metrics_node --ros-args --params-file <this file>
metrics_node:
  ros__parameters:
    # Table 1 of the paper (ICINCO 2022): robot and CLF parameters, SI units.
    r: 0.055          # body radius [m]
    d_iw: 0.105       # inter-wheel distance [m]
    d_bar: 0.1595     # CLF target distance, 2.9 r [m]
    d_min: 0.1155     # pole of the weight W, 2.1 r [m]
    v_r0: -0.2        # mode 0 (rotate in place): right wheel [m/s]
    v_l0: 0.2         # mode 0: left wheel [m/s]
    v_r1: -0.2        # mode 1 (roto-translate, R = 0.2975 m): right wheel [m/s]
    v_l1: -0.14       # mode 1: left wheel [m/s]
    T: 0.033          # sampling period [s]
    integrator: exact # exact arc integration, or euler
    num_robots: 6
    robot_prefix: robot
    strategy: clf_ca    # the controller's, for V and V-dot
    target_x: 0.0
    target_y: 0.0
    pose_timeout: 0.2   # [s]
    record: true
    bag_dir: bags
    run_name: ''        # empty: run_<date>_<time>
    stop_after: 0.0     # [s]; 0 = until SIGINT/SIGTERM

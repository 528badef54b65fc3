# Parameters of simulator_node. Use with:
#   ros2 run swarm_kinematic_sim simulator_node --ros-args --params-file <this file>
simulator_node:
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
    seed: 1
    arena_width: 3.2    # Robotarium arena [m]
    arena_height: 2.0   # [m]
    timing_mode: lockstep
    duration: 40.0      # simulated seconds, then the node exits [s]
    min_subscribers: 2  # controller and recorder on every pose topic before step 0
    start_delay: 0.25   # after discovery matched, before step 0 [s]
    resend_period: 0.5  # [s]

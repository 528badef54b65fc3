# Parameters of the swarm graph: one file for every node. Use with
#   ros2 run <package> <node> --ros-args --params-file <this file> [-p name:=value ...]
# (installed as share/swarm_ros/config/swarm.yaml). Defaults: Table 1 of the paper
# (ICINCO 2022), SI units. test/test_parameter_file.py checks that this file lists every
# parameter each node declares, with the default of its package's table (<package>.specs;
# the shared ones in swarm_ros/wiring.py). A plant is any package of the entry-point group
# swarm_clf.plants; it may have a section here (as simulator_node and robotarium_plant do)
# or run on its table's defaults.
# The node sections are /**/<node> so the file applies in any namespace (-r __ns:=/lab1).
# The shared /** section comes last: a plain -p name:=value lands in it, and rclpy applies
# matching sections in file order, so the -p wins over a node section only from there.

/**/simulator_node:
  ros__parameters:
    seed: 1
    initial_poses: []   # [x0, y0, theta0, x1, ...] [m, m, rad]; empty: random poses from seed
    arena_width: 3.2    # Robotarium arena [m]
    arena_height: 2.0   # [m]
    timing_mode: lockstep  # lockstep | realtime
    duration: 40.0      # simulated seconds, then the node exits [s]; 0 = forever
    wait_for: [controller_node, metrics_node]  # lockstep: matched by name before step 0
    start_timeout: 60.0  # lockstep: then name the missing nodes and exit 1 [s]; 0 = forever
    start_delay: 0.25   # after discovery matched, before step 0 [s]
    resend_period: 0.5  # [s]
    bit_deadline: 1     # realtime: no bit within this many periods -> mode 0 [periods]

# The Robotarium's simulator (rps) as the plant, in simulator_node's place; give every
# node integrator:=euler, as rps integrates.
/**/robotarium_plant:
  ros__parameters:
    seed: 1
    initial_poses: []   # [x0, y0, theta0, x1, ...] [m, m, rad]; empty: random poses from seed
    timing_mode: lockstep  # lockstep | realtime
    duration: 40.0      # simulated seconds, then the node exits [s]; 0 = forever
    wait_for: [controller_node, metrics_node]  # lockstep: matched by name before step 0
    start_timeout: 60.0  # lockstep: then name the missing nodes and exit 1 [s]; 0 = forever
    start_delay: 0.25   # after discovery matched, before step 0 [s]
    resend_period: 0.5  # [s]
    bit_deadline: 1     # realtime: no bit within this many periods -> mode 0 [periods]
    arena_margin: 0.055  # random initial poses this far inside the arena [-1.6, 1.6] x [-1, 1] [m]
    barrier_certificate: none  # none | unicycle | unicycle_with_boundary (rps)
    safety_radius: 0.12  # barrier certificate [m]; rps refuses less

# MuJoCo physics as the plant (swarm_mujoco): every physical constant, most of them guesses.
/**/mujoco_plant:
  ros__parameters:
    seed: 1
    initial_poses: []   # [x0, y0, theta0, x1, ...] [m, m, rad]; empty: random poses from seed
    arena_width: 3.2    # Robotarium arena [m]
    arena_height: 2.0   # [m]
    physics_timestep: 0.002 # largest MuJoCo step [s]; T is cut into ceil(T / it) equal steps
    body_height: 0.03       # robot disc [m] (guess)
    body_mass: 0.25         # disc with casters [kg] (guess)
    wheel_radius: 0.016     # [m] (guess: rps's GRITSbot wheel)
    wheel_width: 0.006      # [m] (guess)
    wheel_mass: 0.01        # one wheel [kg] (guess)
    wheel_friction: 0.8     # wheel-floor, slips beyond it [-] (guess)
    wheel_armature: 1.0e-05 # at a wheel hinge [kg m^2] (guess; keeps the servo stable)
    wheel_damping: 1.0e-06  # wheel hinge [N m s/rad] (guess)
    servo_gain: 0.02        # wheel velocity servo kv [N m s/rad] (guess)
    max_torque: 0.05        # wheel servo [N m] (guess)
    max_wheel_speed: 25.0   # set point limit [rad/s] (guess)
    max_wheel_accel: 0.0    # set point slew limit [rad/s^2]; 0 = none
    caster_radius: 0.008    # front and back spheres [m] (guess)
    caster_offset: 0.035    # from the centre along the heading [m] (guess)
    caster_friction: 0.005  # caster-floor [-] (guess)
    body_friction: 0.3      # disc-disc [-] (guess)
    command_input: modes    # modes | cmd_vel (TwistStamped <prefix>_<i>/cmd_vel)
    pose_latency: 0         # poses published this many periods late [periods]
    pose_noise_xy: 0.0      # bound of uniform noise on x and y [m] (seeded)
    pose_noise_theta: 0.0   # bound of uniform noise on theta [rad] (seeded)
    pose_qos: reliable      # reliable | sensor (best effort, as mocap drivers; realtime only)
    odometry: false         # also nav_msgs/Odometry from wheel encoders on <prefix>_<i>/odom
    timing_mode: lockstep  # lockstep | realtime
    duration: 40.0      # simulated seconds, then the node exits [s]; 0 = forever
    wait_for: [controller_node, metrics_node]  # lockstep: matched by name before step 0
    start_timeout: 60.0  # lockstep: then name the missing nodes and exit 1 [s]; 0 = forever
    start_delay: 0.25   # after discovery matched, before step 0 [s]
    resend_period: 0.5  # [s]
    bit_deadline: 1     # realtime: no bit within this many periods -> mode 0 [periods]

/**/controller_node:
  ros__parameters:
    strategy: clf_ca    # a strategy of swarm_core.strategies (README's strategy table)
    target_x: 0.0       # clf_track target [m]
    target_y: 0.0
    shield: true        # collision shield of the shielded strategies; false: the exact law
    pose_timeout: 0.2   # [s]
    max_stamp_jump: 10.0  # [s]
    wait_for: []        # lockstep: readers of the first decision, e.g. [metrics_node]
    stale_obstacle_timeout: 5.0  # a silent robot stays an obstacle this long [s]
    stats_period: 10.0  # [s]
    bounds: []          # shield rectangle [xmin, xmax, ymin, ymax] [m]; empty: none
    bounds_margin: 0.0  # [m]
    shield_margin: 0.0  # robust shield: bound on each pose's error per period [m]
    plant_latency: 0    # the plant's poses are this late, brought forward [periods]
    kernel: auto        # auto | numpy | numba | tree (clf_ca, clf_track)
    pose_delay: 0       # imperfect links [samples] (swarm_core.links)
    bit_delay: 0        # [samples]
    pose_loss: 0.0      # probability per pose
    bit_loss: 0.0       # probability per bit
    pose_noise: 0.0     # [m]
    heading_noise: 0.0  # [rad]
    compensate: false   # predict poses through the bits sent
    link_seed: 0
    pose_type: geometry_msgs/msg/PoseStamped  # or nav_msgs/msg/Odometry
    pose_qos: reliable  # reliable | sensor (best effort)
    decide_on: stamps   # stamps (one stamp per pose set) | clock (every T, latest poses)
    max_pose_age: 0.2   # decide_on clock: staleness limit [s]
    extrapolate: true   # decide_on clock: poses brought to the decision time

/**/metrics_node:
  ros__parameters:
    pose_timeout: 0.2   # [s]
    max_stamp_jump: 10.0  # [s]
    record: true
    bag_dir: bags
    run_name: ''        # empty: run_<date>_<time>
    exit_at_end: true   # close the bag and exit when the plant's run is over
    end_timeout: 5.0    # wait this long for the rest of the last step [s]
    pose_type: geometry_msgs/msg/PoseStamped  # or nav_msgs/msg/Odometry
    pose_qos: reliable  # reliable | sensor (best effort)
    decide_on: stamps   # as the controller's
    max_pose_age: 0.2   # decide_on clock [s]
    extrapolate: true   # decide_on clock

/**/markers_node:
  ros__parameters:
    rate: 10.0          # marker arrays per second of the poses' time [Hz]
    frame_id: world     # RViz's fixed frame
    pose_timeout: 0.2   # [s]
    max_stamp_jump: 10.0  # [s]
    target_x: 0.0       # clf_track target shown [m]
    target_y: 0.0

/**/cmd_vel_adapter:
  ros__parameters:
    message_type: twist_stamped  # twist_stamped (diff_drive_controller) | twist
    cmd_vel_topic: cmd_vel       # under each robot's name: <prefix>_<i>/<cmd_vel_topic>
    frame_id: base_link
    publish_period: 0.05         # commands sent again [s]
    bit_timeout: 0.5             # zero twist after this long without a bit [s]
    max_linear_speed: 0.0        # platform limit [m/s]; 0 = none
    max_angular_speed: 0.0       # [rad/s]; 0 = none
    limit_mode: scale            # scale | clip
    robot_wheel_speeds: []       # per robot [v_r0, v_l0, v_r1, v_l1] x N [m/s]

/**/replay_node:
  ros__parameters:
    bag: ''             # rosbag2 directory or .mcap file to replay
    rate: 1.0           # speed factor
    loop: false
    topics: []          # [/robot_0/pose, ...]; empty: every topic but /swarm/run_info
    topic_regex: ''
    start_offset: 0.0   # [s]
    wait_for_subscribers: 0
    wait_timeout: 10.0  # [s]

# Shared by every swarm node (plants, controller, recorder, markers): the robot model and
# the swarm.
# This section comes last on purpose: rclpy applies the sections that match a node in
# file order, and a plain `-p name:=value` on the command line belongs to this section,
# so it overrides the node sections above only if this one comes after them.
/**:
  ros__parameters:
    r: 0.055            # body radius [m]
    d_iw: 0.105         # inter-wheel distance [m]
    d_bar: 0.1595       # CLF target distance, 2.9 r [m]
    d_min: 0.1155       # pole of the weight W, 2.1 r [m]
    v_r0: -0.2          # mode 0 (rotate in place): right wheel [m/s]
    v_l0: 0.2           # mode 0: left wheel [m/s]
    v_r1: -0.2          # mode 1 (roto-translate, R = 0.2975 m): right wheel [m/s]
    v_l1: -0.14         # mode 1: left wheel [m/s]
    T: 0.033            # sampling period [s]
    integrator: exact   # exact arc integration, or euler
    d_safe: 0.1155      # collision shield: no pair closer within a period, d_min [m]
    num_robots: 6
    robot_prefix: robot # topics /robot_<i>/pose and /robot_<i>/mode
    transport: per_robot  # per_robot | batched (swarm/poses, swarm/modes) | both

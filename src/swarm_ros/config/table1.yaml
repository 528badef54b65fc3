# Robot profile table1: the robot model of Table 1 of the paper (ICINCO 2022), SI units.
# Apply after swarm.yaml, whose /** section it overrides (rclpy applies files in order):
#   --ros-args --params-file swarm.yaml --params-file table1.yaml
# (ros2 launch swarm_bringup swarm.launch.xml profile:=table1). The values are
# swarm_core.profiles.profile_values('table1'); test/test_profile_files.py checks that.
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
    d_safe: 0.1155      # collision shield: no pair closer within a period, d_min [m]

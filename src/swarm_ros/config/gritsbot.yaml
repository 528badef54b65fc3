# Robot profile gritsbot: the Robotarium's GRITSbot as its simulator V2 models it (wheel
# base 0.11 m, wheel radius 0.016 m, wheel speeds at most 12.5 rad/s = 0.2 m/s), SI units.
# Apply after swarm.yaml, whose /** section it overrides (rclpy applies files in order):
#   --ros-args --params-file swarm.yaml --params-file gritsbot.yaml
# (ros2 launch swarm_bringup swarm.launch.xml profile:=gritsbot). The values are
# swarm_core.profiles.profile_values('gritsbot') (its docstring says why);
# test/test_profile_files.py checks that.
/**:
  ros__parameters:
    r: 0.055            # body radius [m]
    d_iw: 0.11          # inter-wheel distance: V2's BASE_LENGTH [m]
    d_bar: 0.1595       # CLF target distance, 2.9 r [m]
    d_min: 0.1155       # pole of the weight W, 2.1 r [m]
    v_r0: -0.19         # mode 0 (rotate in place): right wheel, 95 % of the limit [m/s]
    v_l0: 0.19          # mode 0: left wheel [m/s]
    v_r1: -0.19         # mode 1 (roto-translate, R = 0.312 m): right wheel [m/s]
    v_l1: -0.133        # mode 1: left wheel, 0.7 v_r1 as Table 1's [m/s]
    T: 0.033            # sampling period: V2's TIME_STEP [s]
    d_safe: 0.2         # axles: collision discs (0.135 m, 0.025 m ahead) 0.15 m apart [m]

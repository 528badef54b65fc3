<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>swarm_mujoco</name>
  <version>0.1.0</version>
  <description>The swarm on MuJoCo physics as the plant of the swarm graph: differential-drive robots generated as MJCF (disc body, wheel velocity servos with torque limits, slipping wheel-floor friction, casters, contacts between robots), with optional pose latency, noise and sensor-data QoS, optional wheel odometry, and the physical contacts in the run's description.</description>
  <maintainer email="swarm-clf@example.com">swarm_clf developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>swarm_interfaces</exec_depend>
  <exec_depend>swarm_core</exec_depend>
  <exec_depend>swarm_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- mujoco comes from PyPI (no rosdep key), pinned in requirements-py.txt; see README. -->

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

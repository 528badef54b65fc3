<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>swarm_recorder</name>
  <version>0.1.0</version>
  <description>The swarm_clf metrics recorder node (kappa, delta and delta~ of every decided step, recorded with the whole run to an MCAP bag) and the bag replay node.</description>
  <maintainer email="swarm-clf@example.com">swarm_clf developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>swarm_interfaces</exec_depend>
  <exec_depend>swarm_core</exec_depend>
  <exec_depend>swarm_ros</exec_depend>
  <exec_depend>swarm_analysis</exec_depend>
  <exec_depend>python3-numpy</exec_depend>


  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>swarm_analysis</name>
  <version>0.1.0</version>
  <description>Offline tooling of swarm_clf bags: MCAP/rosbag2 bag writing and reading with truncation recovery, the run model, the Table 2 analysis (swarm_analyze), figures and animations.</description>
  <maintainer email="swarm-clf@example.com">swarm_clf developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>swarm_interfaces</exec_depend>
  <exec_depend>swarm_core</exec_depend>
  <exec_depend>swarm_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- rosbags, mcap and mcap-ros2-support come from PyPI (no rosdep keys); see README. -->

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>swarm_bringup</name>
  <version>0.1.0</version>
  <description>Runs the whole swarm graph: launch files (swarm, live robots, replay), the in-process lockstep runner and the experiment runner (swarm_experiment) over the simulator, controller and metrics nodes.</description>
  <maintainer email="swarm-clf@example.com">swarm_clf developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>swarm_core</exec_depend>
  <exec_depend>swarm_interfaces</exec_depend>
  <exec_depend>swarm_ros</exec_depend>
  <exec_depend>swarm_kinematic_sim</exec_depend>
  <exec_depend>swarm_clf_controller</exec_depend>
  <exec_depend>swarm_analysis</exec_depend>
  <exec_depend>swarm_recorder</exec_depend>
  <exec_depend>swarm_robotarium</exec_depend>
  <exec_depend>swarm_robots</exec_depend>
  <exec_depend>python3-dask</exec_depend>
  <exec_depend>python3-distributed</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- The launch files; a real ROS 2 Jazzy install has both (PyPI has neither). -->
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>launch_xml</exec_depend>

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>swarm_core</name>
  <version>0.1.0</version>
  <description>Pure NumPy/SciPy core of the swarm: the robot model (parameters and their validator, dynamics, initial conditions, geometry), the switched-CLF laws and the SA baseline, metrics, delta*, rollouts and the pose-set join. It imports no rclpy and no message package.</description>
  <maintainer email="swarm-clf@example.com">swarm_clf developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

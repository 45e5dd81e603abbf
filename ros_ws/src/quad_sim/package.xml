<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_sim</name>
  <version>0.1.0</version>
  <description>6-DOF quadrotor simulator node (RK4, disturbances, failsafe) and the /clock source.</description>
  <maintainer email="maintainers@quadrotor-tracking.org">Quadrotor tracking maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>quad_core</exec_depend>
  <!-- the kernel, compiled at build (Cython pure-Python mode) and imported where it is not -->
  <depend>cython3</depend>
  <build_depend>quad_core</build_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-mujoco-core-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

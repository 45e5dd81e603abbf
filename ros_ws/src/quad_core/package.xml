<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_core</name>
  <version>0.1.0</version>
  <description>Shared math (rotations, jets, trajectories, state), message conversions, QoS profiles and node helpers.</description>
  <maintainer email="maintainers@quadrotor-tracking.org">Quadrotor tracking maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- kernels.extensions: the kernels' build rule, run by the setup.py of the packages with kernels -->
  <exec_depend>cython3</exec_depend>
  <exec_depend>python3-setuptools</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-scipy</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

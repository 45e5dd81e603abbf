<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_bringup</name>
  <version>0.1.0</version>
  <description>Scenario configs, graph descriptions, the harness that runs them, the flights and their report commands.</description>
  <maintainer email="maintainers@quadrotor-tracking.org">Quadrotor tracking maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>quad_core</exec_depend>
  <exec_depend>quad_sim</exec_depend>
  <exec_depend>quad_control</exec_depend>
  <exec_depend>quad_estimator</exec_depend>
  <exec_depend>quad_topology</exec_depend>
  <exec_depend>quad_offline</exec_depend>
  <exec_depend>quad_analysis</exec_depend>
  <exec_depend>quad_recorder</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>
  <test_depend>python3-websockets</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_bench</name>
  <version>0.1.0</version>
  <description>Benchmarks (the kernels, the graph against a relay stand-in, scaling, free-running) and the fault matrix: what the graph costs, how fast it goes, what it survives.</description>
  <maintainer email="maintainers@quadrotor-tracking.org">Quadrotor tracking maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>quad_bringup</exec_depend>
  <exec_depend>quad_campaign</exec_depend>
  <exec_depend>quad_analysis</exec_depend>
  <exec_depend>quad_offline</exec_depend>
  <exec_depend>quad_recorder</exec_depend>
  <exec_depend>quad_control</exec_depend>
  <exec_depend>quad_sim</exec_depend>
  <exec_depend>quad_core</exec_depend>
  <exec_depend>quad_topology</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pyarrow-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

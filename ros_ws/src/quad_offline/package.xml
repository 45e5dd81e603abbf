<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_offline</name>
  <version>0.1.0</version>
  <description>Offline lock-step runners (no ROS): the node graph's cores in one loop.</description>
  <maintainer email="maintainers@quadrotor-tracking.org">Quadrotor tracking maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>quad_core</exec_depend>
  <exec_depend>quad_sim</exec_depend>
  <exec_depend>quad_control</exec_depend>
  <exec_depend>quad_topology</exec_depend>
  <exec_depend>quad_estimator</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-yaml</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_study</name>
  <version>0.1.0</version>
  <description>Offline studies over generated formations (no ROS): the thesis's information on formations nobody tuned.</description>
  <maintainer email="maintainers@quadrotor-tracking.org">Quadrotor tracking maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>quad_offline</exec_depend>
  <exec_depend>quad_analysis</exec_depend>
  <exec_depend>quad_topology</exec_depend>
  <exec_depend>quad_bringup</exec_depend>
  <exec_depend>quad_campaign</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

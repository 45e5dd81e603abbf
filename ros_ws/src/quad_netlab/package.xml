<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_netlab</name>
  <version>0.1.0</version>
  <description>The network lab: the formation across network namespaces joined by veth links on one machine (multihost), link delay and loss (tc netem, or the userspace link linkem), partitions.</description>
  <maintainer email="maintainers@quadrotor-tracking.org">Quadrotor tracking maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>quad_bringup</exec_depend>
  <exec_depend>quad_recorder</exec_depend>
  <exec_depend>iproute2</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

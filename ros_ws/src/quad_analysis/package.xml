<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_analysis</name>
  <version>0.1.0</version>
  <description>Analysis of runs: bags read into arrays, the thesis's metrics, figures like the thesis's, the HTML report. Takes logs and configuration and computes; flies nothing (no rclpy).</description>
  <maintainer email="maintainers@quadrotor-tracking.org">Quadrotor tracking maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>quad_core</exec_depend>
  <exec_depend>quad_control</exec_depend>
  <exec_depend>quad_recorder</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-mujoco-core-pip</exec_depend>
  <exec_depend>python3-opengl</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-imageio-ffmpeg-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>quad_offline</test_depend>
  <test_depend>quad_sim</test_depend>
  <test_depend>quad_topology</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

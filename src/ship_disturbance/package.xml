<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ship_disturbance</name>
  <version>0.1.0</version>
  <description>Wind (Blendermann 1994) and Morison wave loads (Airy, JONSWAP) on the catamaran (ROS-free core) and the disturbance node.</description>
  <maintainer email="ship-sil@example.org">ship SIL developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ship_graph</exec_depend>
  <exec_depend>ship_plant</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <!-- python3-numba: rosdep's python.yaml (stored copy) maps it for Ubuntu bionic and focal
       only, so rosdep may not resolve it on noble (Jazzy); docker/Dockerfile apt-installs
       python3-numba directly. -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

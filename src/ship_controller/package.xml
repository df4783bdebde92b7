<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ship_controller</name>
  <version>0.1.0</version>
  <description>Udwadia-Kalaba constraint force Q^c and uncertainty compensation Q^u (ROS-free core) and the controller node.</description>
  <maintainer email="ship-sil@example.org">ship SIL developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ship_graph</exec_depend>
  <exec_depend>ship_plant</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-sympy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-scipy</exec_depend>  <!-- the allocation's fallback (scipy.optimize.lsq_linear) -->
  <!-- No rosdep key for the allocation's QP solvers: daqp (pinned in requirements.txt,
       installed with pip as docker/Dockerfile does), quadprog and osqp (used if installed). -->
  <!-- python3-numba: rosdep maps it for Ubuntu bionic and focal only, not noble (Jazzy);
       docker/Dockerfile apt-installs it. -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-yaml</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

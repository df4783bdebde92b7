<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ship_sensors</name>
  <version>0.1.0</version>
  <description>The ship's sensors (GNSS, IMU, compass with noise, bias, rate and latency; ROS-free core), the sensor node, and the estimator over them (odometry/filtered).</description>
  <maintainer email="ship-sil@example.org">ship SIL developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ship_graph</exec_depend>
  <exec_depend>ship_plant</exec_depend>  <!-- ship_plant.jit: the numba options of every kernel -->
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>  <!-- see ship_plant/package.xml on its rosdep key -->
  <exec_depend>python3-pymap3d</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-scipy</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

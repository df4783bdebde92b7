<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ship_recorder</name>
  <version>0.1.0</version>
  <description>The recorder node: rosbag2 MCAP bags of a run (through rosbags and mcap), the tf frames and markers it writes into them, and bag recovery.</description>
  <maintainer email="ship-sil@example.org">ship SIL developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ship_graph</exec_depend>
  <exec_depend>ship_plant</exec_depend>
  <exec_depend>ship_controller</exec_depend>
  <!-- the recorder imports these message packages by name, from its topic table (run_topics) -->
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>  <!-- /parameter_events -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-sympy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>  <!-- frames' path lines: contourpy, which matplotlib brings and has no key of its own -->
  <exec_depend>python3-rosbags-pip</exec_depend>  <!-- rosbags: writes the bags -->
  <!-- No rosdep key exists for mcap (the bag recovery's reader; no python3-mcap-pip in
       rosdistro's rosdep/python.yaml): pip installs it, at the version requirements.txt
       pins, as docker/Dockerfile does.  Nor for foxglove (foxglove-sdk on PyPI: the live view's
       WebSocket server, ship_recorder.live_view). -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ship_bringup</name>
  <version>0.1.0</version>
  <description>Scenarios, views and the ship-sim runner that brings the ship SIL graph up: process supervision, the fork server, composition, the scenario checks.</description>
  <maintainer email="ship-sil@example.org">ship SIL developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ship_graph</exec_depend>
  <exec_depend>ship_recorder</exec_depend>
  <exec_depend>ship_analysis</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>  <!-- the progress bar and ship-sim node: the plant's /diagnostics -->
  <!-- the runner starts these packages' nodes as processes (python -m), it imports none -->
  <exec_depend>ship_plant</exec_depend>
  <exec_depend>ship_controller</exec_depend>
  <exec_depend>ship_disturbance</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-setproctitle</exec_depend>  <!-- forked nodes' command lines -->

  <!-- launch/ship_sim.launch.py, for `ros2 launch` (not in the PyPI wheels: ship-sim needs neither) -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

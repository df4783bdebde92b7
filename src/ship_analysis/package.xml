<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ship_analysis</name>
  <version>0.1.0</version>
  <description>Metrics and figures of a run, read from its bag.</description>
  <maintainer email="ship-sil@example.org">ship SIL developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ship_graph</exec_depend>
  <exec_depend>ship_recorder</exec_depend>
  <exec_depend>ship_plant</exec_depend>
  <exec_depend>ship_controller</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>  <!-- also brings contourpy, which has no key of its own -->
  <exec_depend>python3-rosbags-pip</exec_depend>  <!-- rosbags: reads the bags -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

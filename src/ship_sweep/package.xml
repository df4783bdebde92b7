<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ship_sweep</name>
  <version>0.1.0</version>
  <description>Robustness sweeps: the sweep file and its design, the batched in-process engine, execution on Dask, the report, and the replay of a sample over DDS.</description>
  <maintainer email="ship-sil@example.org">ship SIL developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ship_bringup</exec_depend>
  <exec_depend>ship_analysis</exec_depend>
  <exec_depend>ship_recorder</exec_depend>
  <exec_depend>ship_plant</exec_depend>
  <exec_depend>ship_controller</exec_depend>
  <exec_depend>ship_disturbance</exec_depend>
  <exec_depend>ship_sensors</exec_depend>
  <exec_depend>ship_graph</exec_depend>  <!-- the engine: the sensed samples' odometry messages -->
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-scipy</exec_depend>  <!-- the Latin hypercube (scipy.stats.qmc) -->
  <!-- No rosdep key for dask, distributed (Dask's scheduler and workers) and pyarrow (the Parquet
       results): rosdistro's rosdep/python.yaml has neither python3-dask, python3-distributed,
       python3-pyarrow nor their -pip keys.  pip installs them at the versions requirements.txt pins. -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

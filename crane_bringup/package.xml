<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>crane_bringup</name>
  <version>0.1.0</version>
  <description>Bringup supervisor, parameter files, scenarios, MCAP record/replay and the report.</description>
  <maintainer email="crane-antisway@example.com">Crane anti-sway team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-pandas</exec_depend>
  <exec_depend>python3-dask</exec_depend>
  <exec_depend>python3-distributed</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>crane_common</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rosbags</exec_depend>
  <exec_depend>mcap</exec_depend>
  <exec_depend>crane_interfaces</exec_depend>
  <exec_depend>crane_sim</exec_depend>
  <exec_depend>crane_shaper</exec_depend>
  <exec_depend>crane_trajectory</exec_depend>
  <exec_depend>crane_drive</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

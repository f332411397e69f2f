<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>crane_common</name>
  <version>0.1.0</version>
  <description>Shared glue for the crane nodes: parameter declaration and validation from specs, the crane description, the sway frequency and impulse-shaper table, diagnostics, stamps, the lockstep barrier.</description>
  <maintainer email="crane-antisway@example.com">Crane anti-sway team</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>crane_interfaces</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>aba_status</name>
  <version>0.1.0</version>
  <description>What the coach's operator sees and what goes to the office: the coach status aggregator (/diagnostics_agg), the live status page (aba-status) and the run bundle (aba-export).</description>
  <maintainer email="maintainers@aba-crossing.org">ABA crossing maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>aba_msgs</exec_depend>
  <exec_depend>aba_acquisition</exec_depend>
  <exec_depend>crossing_detector</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-aiohttp</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>aba_bringup</name>
  <version>0.1.0</version>
  <description>Suite-wide bring-up: aba-bringup (profiles of the suite's nodes, supervised) and aba-service (systemd unit for the coach PC).</description>
  <maintainer email="maintainers@aba-crossing.org">ABA crossing maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>aba_acquisition</exec_depend>
  <exec_depend>crossing_detector</exec_depend>
  <exec_depend>crossing_sim_bridge</exec_depend>
  <exec_depend>aba_status</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

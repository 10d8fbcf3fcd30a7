<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hydro_identification</name>
  <version>0.1.0</version>
  <description>Identification: hydro-identify (fit, validate, diagnose), topic maps, signals, conditioning, output error, diagnosis.</description>
  <maintainer email="hydro@example.org">hydro developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>hydro_msgs_py</exec_depend>
  <exec_depend>hydro_plants</exec_depend>
  <exec_depend>hydro_controllers</exec_depend>
  <exec_depend>hydro_recording</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rosbags</exec_depend>
  <exec_depend>python3-mcap</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

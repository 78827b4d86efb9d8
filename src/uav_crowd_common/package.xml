<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uav_crowd_common</name>
  <version>0.1.0</version>
  <description>What every uav-crowd node shares: topic and service names, QoS profiles, parameter descriptors, and a clean run loop.</description>
  <maintainer email="dev@uav-crowd.example.org">uav-crowd developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sim_world</name>
  <version>0.1.0</version>
  <description>Grid-world simulator of the crowdsourced multi-UAV logistics scenario, its stressors, MCAP recording and replay, and the world node.</description>
  <maintainer email="dev@uav-crowd.example.org">uav-crowd developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>uav_crowd_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>service_msgs</exec_depend>
  <exec_depend>uav_crowd_common</exec_depend>
  <exec_depend>edge_orchestrator</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

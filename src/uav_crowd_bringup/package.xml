<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uav_crowd_bringup</name>
  <version>0.1.0</version>
  <description>Brings the uav-crowd system up: the launcher (ros2 run semantics, one process per node or all in one), the demo, and the default parameters.</description>
  <maintainer email="dev@uav-crowd.example.org">uav-crowd developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>uav_crowd_common</exec_depend>
  <exec_depend>sim_world</exec_depend>
  <exec_depend>planner_node</exec_depend>
  <exec_depend>edge_orchestrator</exec_depend>
  <exec_depend>uav_agent</exec_depend>
  <exec_depend>uav_crowd_eval</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

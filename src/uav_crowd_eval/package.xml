<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uav_crowd_eval</name>
  <version>0.1.0</version>
  <description>The in-process episode runner (world, orchestrator, planner and policies composed) and the batch evaluator that regenerates the paper's Section 5 tables and figures.</description>
  <maintainer email="dev@uav-crowd.example.org">uav-crowd developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>sim_world</exec_depend>
  <exec_depend>uav_agent</exec_depend>
  <exec_depend>planner_node</exec_depend>
  <exec_depend>edge_orchestrator</exec_depend>
  <exec_depend>uav_crowd_common</exec_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

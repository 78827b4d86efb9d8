# One service per node. All share the host's network namespace so DDS discovery stays on
# this host; ROS_DOMAIN_ID keeps this run apart from others on the same machine.
x-node: &node
  image: uav-crowd:latest
  build:
    context: ..
    dockerfile: docker/Dockerfile
  network_mode: host
  ipc: host
  environment:
    ROS_DOMAIN_ID: "${ROS_DOMAIN_ID:-42}"
    ROS_AUTOMATIC_DISCOVERY_RANGE: "${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"

services:
  world:
    <<: *node
    command: ["ros2", "run", "sim_world", "world_node", "--ros-args", "-r", "__node:=world", "-p", "n_uavs:=3"]
  orchestrator:
    <<: *node
    command: ["ros2", "run", "edge_orchestrator", "orchestrator", "--ros-args", "-r", "__node:=orchestrator"]
  planner:
    <<: *node
    command: ["ros2", "run", "planner_node", "planner", "--ros-args", "-r", "__node:=planner"]
  uav_0:
    <<: *node
    command: ["ros2", "run", "uav_agent", "agent", "--ros-args", "-r", "__node:=uav_0", "-p", "uav_index:=0"]
  uav_1:
    <<: *node
    command: ["ros2", "run", "uav_agent", "agent", "--ros-args", "-r", "__node:=uav_1", "-p", "uav_index:=1"]
  uav_2:
    <<: *node
    command: ["ros2", "run", "uav_agent", "agent", "--ros-args", "-r", "__node:=uav_2", "-p", "uav_index:=2"]

# uav-crowd as containers, one service per role, on one host (docs/running.md, "Containers").
#   make image
#   keystore create ~/uav-crowd-keystore --uavs 5 && keystore split ~/uav-crowd-keystore keys --uavs 5
#   chown -R 1000:1000 keys              # the image's user reads its secret
#   docker compose -f docker/compose.yaml up --abort-on-container-exit
# Host networking: DDS discovery as for processes on this host; ROS_DOMAIN_ID and
# ROS_AUTOMATIC_DISCOVERY_RANGE come from the environment. Each service mounts only its own
# keys as the secret /run/secrets/keystore (uav_crowd_bringup.service refuses any other).
# No port is opened but DDS's and, with UAV_CROWD_LIVE set, Foxglove's.

x-node: &node
  image: uav-crowd:latest
  network_mode: host
  ipc: host
  ulimits:   # within this project's machines' hard limits (podman's defaults exceed them)
    nofile: {soft: 20000, hard: 20000}
    nproc: {soft: 20000, hard: 20000}
  environment: &env
    ROS_DOMAIN_ID: "${ROS_DOMAIN_ID:-42}"
    ROS_AUTOMATIC_DISCOVERY_RANGE: "${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
    UAV_CROWD_UAVS: "${UAV_CROWD_UAVS:-5}"
    UAV_CROWD_SEED: "${UAV_CROWD_SEED:-0}"
    UAV_CROWD_EPISODES: "${UAV_CROWD_EPISODES:-3}"
    UAV_CROWD_METHOD: "${UAV_CROWD_METHOD:-proposed}"
    UAV_CROWD_LAUNCH_ARGS: "${UAV_CROWD_LAUNCH_ARGS:-}"

services:
  world:
    <<: *node
    # every peer is in another container, started in any order: a longer discovery wait
    command: ["world", "--record", "/data/${UAV_CROWD_RUN:-demo}.mcap",
              "--param", "world:discovery_timeout_s=120"]
    volumes: ["recordings:/data"]
    secrets: [{source: world_keys, target: keystore}]
  orchestrator:
    <<: *node
    command: ["orchestrator", "--ledger", "/data/${UAV_CROWD_RUN:-demo}.ledger.jsonl"]
    volumes: ["recordings:/data"]
    secrets: [{source: orchestrator_keys, target: keystore}]
  planner:
    <<: *node
    command: ["planner"]
    secrets: [{source: planner_keys, target: keystore}]
  viz:   # UAV_CROWD_LIVE=0.0.0.0:8765 also serves every topic to Foxglove (WebSocket) there
    <<: *node
    command: ["viz", "--live", "${UAV_CROWD_LIVE:-}"]
  agents:
    <<: *node
    command: ["agents", "--agents-per-process", "${UAV_CROWD_AGENTS_PER_PROCESS:-auto}"]
    secrets: [{source: agents_keys, target: keystore}]

volumes:
  recordings: {}

secrets:   # folders made by `keystore split` (UAV_CROWD_KEYS: where; default docker/../keys)
  world_keys: {file: "${UAV_CROWD_KEYS:-../keys}/world"}
  orchestrator_keys: {file: "${UAV_CROWD_KEYS:-../keys}/orchestrator"}
  planner_keys: {file: "${UAV_CROWD_KEYS:-../keys}/planner"}
  agents_keys: {file: "${UAV_CROWD_KEYS:-../keys}/agents"}

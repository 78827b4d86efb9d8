#!/bin/bash
# The image's entry point: the workspace's environment (tools/env.sh: the venv, install/, and
# loopback discovery unless ROS_AUTOMATIC_DISCOVERY_RANGE says otherwise), then one role's
# checks and launch: `IMAGE ROLE [launcher options]` (uav_crowd_bringup.service).
set -e
# shellcheck disable=SC1091
. /opt/uav-crowd/tools/env.sh ''   # '' : env.sh's own argument, not ours (the role)
exec python -m uav_crowd_bringup.service "$@"

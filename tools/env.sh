# Source this to use the built workspace: `. tools/env.sh [DOMAIN_ID]` (bash). Sets up the venv,
# the colcon install space, and the project's network defaults unless already set: loopback
# discovery and a ROS_DOMAIN_ID of this user's (the launcher uses it, so every shell that sourced
# this joins a launch). `. tools/env.sh 42` joins a launch that printed ROS_DOMAIN_ID=42.
_uc_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck disable=SC1091
. "$_uc_root/.venv/bin/activate"
# The wheels' libraries live in the venv; with this set, ros_wheels_bootstrapper need not re-exec.
export LD_LIBRARY_PATH="$_uc_root/.venv/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
for _d in "$_uc_root"/.venv/lib/python3.11/site-packages/ros_*.libs; do LD_LIBRARY_PATH="$LD_LIBRARY_PATH:$_d"; done
export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1
export AMENT_PREFIX_PATH="$_uc_root/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
if [ -f "$_uc_root/install/setup.bash" ]; then
  COLCON_CURRENT_PREFIX="$_uc_root/install" . "$_uc_root/install/setup.bash"
fi
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
case "${1:-}" in
  ''|*[!0-9]*) export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( $(id -u) % 200 + 1 ))}" ;;  # 1..200, not 0
  *) export ROS_DOMAIN_ID="$1" ;;
esac
unset _uc_root _d

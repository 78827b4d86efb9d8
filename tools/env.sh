# Source this to use the built workspace: `. tools/env.sh` (bash). Sets up the venv, the colcon
# install space, and the project's network defaults (loopback discovery) unless already set.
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
unset _uc_root _d

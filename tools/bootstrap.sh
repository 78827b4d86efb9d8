#!/usr/bin/env bash
# Idempotent setup: venv with pinned wheels, CMake-export fix-up, colcon build of src/.
# Each step is skipped when the inputs it depends on have not changed (stamp files).
# --venv-only stops after step 2: docker/Dockerfile's dependency layer, built before src/ is
# copied in, so that a change of the sources alone does not reinstall the wheels.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
VENV=$ROOT/.venv
PY=${UAV_CROWD_PYTHON:-python3.11}

# One bootstrap at a time per checkout (parallel test runs share the venv and install/).
exec 9>"$ROOT/.bootstrap.lock"
flock 9

stamp_ok() { [ -f "$1" ] && [ "$(cat "$1")" = "$2" ]; }
say() { echo "[bootstrap] $*"; }

# 1. venv + pinned requirements
req_hash=$(sha256sum requirements.txt | cut -d' ' -f1)
if ! stamp_ok .venv/.stamp-requirements "$req_hash"; then
  command -v "$PY" >/dev/null || { echo "bootstrap: $PY not found (Python 3.11 is required)" >&2; exit 1; }
  [ -x "$VENV/bin/python" ] || { say "creating $VENV"; "$PY" -m venv "$VENV"; }
  say "installing pinned requirements (1-2 minutes on a fresh machine)"
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check 'setuptools==79.0.1' 2>&1 | grep -v "is ignored" || true
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r requirements.txt 2>&1 | grep -v "is ignored" || true
  "$VENV/bin/python" -c "import rclpy, torch, mcap, numpy" || { echo "bootstrap: install failed" >&2; exit 1; }
  echo "$req_hash" > .venv/.stamp-requirements
  rm -f .venv/.stamp-cmake-fixup
fi

# 2. The wheels' exported CMake targets name the build machine's interpreter paths.
if [ ! -f .venv/.stamp-cmake-fixup ]; then
  say "pointing the wheels' CMake exports at this interpreter"
  "$VENV/bin/python" tools/fix_cmake_exports.py "$VENV"
  touch .venv/.stamp-cmake-fixup
fi

[ "${1:-}" = "--venv-only" ] && exit 0

# 3. colcon build, skipped when no package input changed. With --symlink-install, edits to
# existing Python modules need no rebuild; new files, data, entry points and interfaces do.
src_hash=$( { find src -type f ! -path '*/__pycache__/*' ! -name '*.pyc' | LC_ALL=C sort;
              find src -type f ! -name '*.py' ! -path '*/__pycache__/*' ! -name '*.pyc' -print0 | LC_ALL=C sort -z | xargs -0 sha256sum; } | sha256sum | cut -d' ' -f1)
if ! stamp_ok install/.stamp-build "$src_hash"; then
  say "colcon build"
  # shellcheck disable=SC1091
  . "$VENV/bin/activate"
  export AMENT_PREFIX_PATH=$VENV CMAKE_PREFIX_PATH=$VENV
  export LD_LIBRARY_PATH=$VENV/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH} _ROS_WHEELS_BOOTSTRAP_COMPLETE=1
  colcon --log-base log build --symlink-install --event-handlers console_cohesion- summary+ \
    --cmake-args -DPython3_EXECUTABLE="$VENV/bin/python" -DBUILD_TESTING=OFF -Wno-dev
  echo "$src_hash" > install/.stamp-build
else
  say "workspace up to date"
fi

"""benchmarks/process_cpu.py: a launch's processes sorted into kinds, and its CPU read from /proc."""
from __future__ import annotations

import os
import pathlib
import subprocess
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import process_cpu  # noqa: E402

PY = "/work/.venv/bin/python"


def test_each_process_by_its_executable_not_its_parameters():
    agent = f"{PY} /ws/install/uav_agent/lib/uav_agent/agent --ros-args -r __node:=uav_3 -p planner:=GA_ACO"
    container = f"{PY} /ws/install/uav_agent/lib/uav_agent/agents --ros-args -r __node:=uav_0 --"
    assert process_cpu.kind(agent) == "agent"     # its parameters name the planner
    assert process_cpu.kind(container) == "agents"
    assert process_cpu.kind(f"{PY} /ws/install/planner_node/lib/planner_node/planner --ros-args") == "planner"
    assert process_cpu.kind(f"{PY} /ws/install/sim_world/lib/sim_world/world_node --ros-args") == "world_node"
    assert process_cpu.kind(f"{PY} /ws/install/sim_world/lib/sim_world/viz --ros-args") == "viz"
    assert process_cpu.kind(f"{PY} -c from multiprocessing.spawn import spawn_main") == "planner worker"


def test_a_busy_child_counts_and_a_sleeping_one_hardly():
    busy = subprocess.Popen([sys.executable, "-c", "import time\nt = time.time()\nwhile time.time() - t < 3: pass"])
    idle = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(3)"])
    try:
        time.sleep(0.5)
        before = process_cpu.descendants(os.getpid())
        time.sleep(1.0)
        after = process_cpu.descendants(os.getpid())
        assert after[busy.pid][0] - before[busy.pid][0] > 0.3
        assert after[idle.pid][0] - before[idle.pid][0] < 0.1
    finally:
        busy.kill(), idle.kill()
        busy.wait(), idle.wait()

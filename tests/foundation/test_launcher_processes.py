"""The launcher starting every node as its own process, as `ros2 run` would."""
from __future__ import annotations

import os
import signal
import sys
import time

import pytest
import rclpy

from launched import Launched, alive
from uav_crowd_bringup.launcher import NodeSpec, find_executable, ros_args

EXPECTED = {"world", "viz", "orchestrator", "planner", "uav_0", "uav_1"}   # viz: on by default


class LaunchProcess(Launched):
    """`launch --uavs 2` in a subprocess, its output collected line by line."""

    def __init__(self, domain_id: int, *extra: str):
        super().__init__([sys.executable, "-m", "uav_crowd_bringup.launcher", "--uavs", "2",
                          "--domain-id", str(domain_id), *extra])


@pytest.fixture
def launch(ros_context):
    from conftest import TEST_DOMAIN_ID  # noqa: the domain of this run

    started = []

    def start(*extra):
        lp = LaunchProcess(TEST_DOMAIN_ID, *extra)
        started.append(lp)
        return lp

    yield start
    for lp in started:
        lp.stop()


def _graph_names(context, timeout_s):
    node = rclpy.create_node("graph_probe", context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
            seen = set(node.get_node_names())
            if EXPECTED <= seen:
                return seen
        return set(node.get_node_names())
    finally:
        executor.remove_node(node)
        executor.shutdown()
        node.destroy_node()


def test_executables_are_found_through_the_ament_index():
    for pkg, exe in [("sim_world", "world_node"), ("edge_orchestrator", "orchestrator"),
                     ("planner_node", "planner"), ("uav_agent", "agent")]:
        path = find_executable(pkg, exe)
        assert path.parts[-3:] == ("lib", pkg, exe)
    with pytest.raises(LookupError, match="no_such_pkg"):
        find_executable("no_such_pkg", "x")
    spec = NodeSpec("sim_world", "world_node", "w", {"seed": 3, "exit_after_discovery": True},
                    "/tmp/p.yaml", {"/a": "/b"})
    assert ros_args(spec) == ["--ros-args", "-r", "__node:=w", "--params-file", "/tmp/p.yaml",
                              "-p", "seed:=3", "-p", "exit_after_discovery:=true", "-r", "/a:=/b"]


# A system that keeps playing until it is stopped: with the default few episodes it may
# finish by itself before the test gets to signal it.
ENDLESS = ("--episodes", "1000000")


def test_all_nodes_discover_each_other_and_sigint_stops_them_cleanly(launch, ros_context):
    lp = launch(*ENDLESS)
    seen = _graph_names(ros_context, timeout_s=10.0)
    assert EXPECTED <= seen, f"missing from the graph: {EXPECTED - seen}"
    assert lp.until(lambda: any("discovered all 5 peers" in l for l in lp.lines), 10.0), lp.lines
    assert all(any(l.startswith(f"[{n}] ") for l in lp.lines) for n in EXPECTED), \
        "every node's output is prefixed with its name"
    pids = lp.pids()
    assert set(pids) == EXPECTED
    t0 = time.monotonic()
    lp.proc.send_signal(signal.SIGINT)
    assert lp.proc.wait(timeout=10) == 0, "\n".join(lp.lines[-20:])
    assert time.monotonic() - t0 < 5.0
    assert not any(alive(p) for p in pids.values())
    assert not any("Traceback" in l for l in lp.lines), "\n".join(lp.lines)


def test_sigkill_of_one_node_stops_the_rest_and_names_it(launch, ros_context):
    lp = launch(*ENDLESS)
    assert lp.until(lambda: len(lp.pids()) == len(EXPECTED), 10.0)
    assert EXPECTED <= _graph_names(ros_context, timeout_s=10.0)
    pids = lp.pids()
    os.kill(pids["planner"], signal.SIGKILL)
    code = lp.proc.wait(timeout=15)
    assert code != 0
    assert any("node planner crashed (signal SIGKILL)" in l for l in lp.lines), "\n".join(lp.lines)
    assert not any(alive(p) for p in pids.values())


def test_world_finishing_ends_the_launch_with_status_zero(launch):
    lp = launch("--param", "world:exit_after_discovery=true")
    assert lp.proc.wait(timeout=30) == 0, "\n".join(lp.lines)
    assert any("[launch] world finished" in l for l in lp.lines)


def test_in_process_mode_runs_every_node_in_one_process(launch):
    lp = launch("--in-process", "--param", "world:exit_after_discovery=true")
    assert lp.proc.wait(timeout=30) == 0, "\n".join(lp.lines)
    assert any("discovered all 5 peers" in l for l in lp.lines), "\n".join(lp.lines)

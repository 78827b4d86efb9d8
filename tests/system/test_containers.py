"""Agent containers (--agents-per-process K): several agent nodes in one process give the
episodes the in-process runner gives, as one process per UAV does (test_parity)."""
from __future__ import annotations

import collections
import re
import time

import pytest
import rclpy

from launched import Launched
from test_parity import EPISODES, launch_system
from uav_agent.container import node_groups
from uav_crowd_bringup.containers import agents_per_process, contain
from uav_crowd_bringup.launcher import NodeSpec, find_executable, launch_environment, ros_args
from uav_crowd_common import names
from uav_crowd_eval.runner import run_batch
from sim_world.core.scenario_io import resolve_scenarios


def _agents(n, **params):
    return [NodeSpec("uav_agent", "agent", f"uav_{i}", {"uav_index": i, "seed": 4, **params}) for i in range(n)]


def test_a_container_command_line_gives_each_agent_its_own_arguments():
    world = NodeSpec("sim_world", "world_node", "world")
    specs = contain([world, *_agents(5)], 2)
    assert [s.name for s in specs] == ["world", "uav_0-uav_1", "uav_2-uav_3", "uav_4"]
    own, groups = node_groups(["agents", "--debug", *ros_args(specs[1])])
    assert own == ["agents", "--debug"]
    assert groups == [ros_args(a) for a in _agents(2)]
    assert contain([world, *_agents(3)], 1) == [world, *_agents(3)]


def test_a_group_left_open_before_the_next_is_refused():
    with pytest.raises(ValueError, match="must end with --"):
        node_groups(["agents", "--ros-args", "-p", "a:=1", "--ros-args", "-p", "a:=2"])


def test_auto_keeps_a_process_per_uav_for_small_fleets_and_few_processes_for_large():
    assert agents_per_process(10, None) == 1
    assert agents_per_process(100, None) == 10 and agents_per_process(200, None) == 20
    assert agents_per_process(200, 1) == 1


@pytest.mark.slow
def test_agents_in_containers_fly_the_runners_episodes(tmp_path):
    from conftest import TEST_DOMAIN_ID

    n, seed, output = 5, 11, []
    nodes = launch_system(tmp_path, TEST_DOMAIN_ID, "proposed", seed, n_uavs=n,
                          extra=("--agents-per-process", "2", "--no-viz"), output=output)
    started = re.findall(r"\[launch\] started (\S+) \(pid \d+\): uav_agent/(\w+)", output[0])
    assert started == [("uav_0-uav_1", "agents"), ("uav_2-uav_3", "agents"), ("uav_4", "agents")]
    source = resolve_scenarios(None, n_uavs=n)[0]
    batch = [r.metrics for r in run_batch(source, seed, range(EPISODES), "proposed")]
    assert len(nodes) == EPISODES
    for k, (ours, ref) in enumerate(zip(nodes, batch)):
        assert ours == ref, f"episode {k}: containers {ours} != runner {ref}"


def _readers_by_node(probe, n_agents, n_processes, timeout_s=60.0):
    """{topic: Counter(node name: subscriptions)} of the fleet-wide topics, once every agent's
    /uav/status publisher is in the graph, each topic has at least one reader per process (a
    process's writers and readers are discovered separately, so a loaded host shows one before
    the other) and the readers have stopped changing for 2 s (an extra reader would show)."""
    def look():
        return {topic: collections.Counter(i.node_name for i in probe.get_subscriptions_info_by_topic(topic))
                for topic in (names.WORLD_TICK, names.ORCH_ASSIGNMENTS)}
    deadline, last, since = time.monotonic() + timeout_s, None, time.monotonic()
    while time.monotonic() < deadline:
        seen = look()
        if seen != last:
            last, since = seen, time.monotonic()
        elif (probe.count_publishers(names.UAV_STATUS) >= n_agents
              and all(sum(readers.values()) >= n_processes for readers in seen.values())
              and time.monotonic() - since > 2.0):
            return seen
        time.sleep(0.1)
    raise AssertionError(f"agents not all up in {timeout_s} s: {last}, "
                         f"{probe.count_publishers(names.UAV_STATUS)} status publishers")


def test_a_containers_agents_hold_one_reader_of_each_fleet_wide_topic_and_a_lone_agent_its_own(ros_context):
    """2 agents in one `agents` process, 1 in an `agent` process, as the launcher starts them."""
    from conftest import TEST_DOMAIN_ID

    agents = _agents(3, n_uavs=3)
    container = contain(agents[:2], 2)[0]
    env = launch_environment(TEST_DOMAIN_ID)
    started = [Launched([str(find_executable("uav_agent", spec.executable)), *ros_args(spec)], env=env)
               for spec in (container, agents[2])]
    probe = rclpy.create_node("reader_probe", context=ros_context)
    try:
        readers = _readers_by_node(probe, 3, len(started))
    finally:
        probe.destroy_node()
        for process in started:
            process.stop()
    assert readers == {topic: {"uav_0": 1, "uav_2": 1} for topic in (names.WORLD_TICK, names.ORCH_ASSIGNMENTS)}

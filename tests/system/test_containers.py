"""Agent containers (--agents-per-process K): several agent nodes in one process give the
episodes the in-process runner gives, as one process per UAV does (test_parity)."""
from __future__ import annotations

import re

import pytest

from test_parity import EPISODES, launch_system
from uav_agent.container import node_groups
from uav_crowd_bringup.containers import agents_per_process, contain
from uav_crowd_bringup.launcher import NodeSpec, ros_args
from uav_crowd_eval.runner import run_batch
from sim_world.core.scenario_io import resolve_scenarios


def _agents(n):
    return [NodeSpec("uav_agent", "agent", f"uav_{i}", {"uav_index": i, "seed": 4}) for i in range(n)]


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

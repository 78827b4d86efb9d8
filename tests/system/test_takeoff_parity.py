"""The take-off rule flies the same in the multi-node system (the agent node's takeoff_gap /
takeoff_clearance) and in the in-process runner (MethodConfig's fields): one rule, in
AgentEpisode, for both drivers."""
from __future__ import annotations

from dataclasses import replace

import pytest

from sim_world.core.scenario_io import resolve_scenarios
from uav_crowd_eval.methods import METHODS
from uav_crowd_eval.runner import run_batch

from test_parity import EPISODES, N_UAVS, launch_system


@pytest.mark.slow
def test_held_uavs_take_off_alike_in_the_nodes_and_the_runner(tmp_path):
    from conftest import TEST_DOMAIN_ID

    seed = 40
    rule = replace(METHODS["proposed"], takeoff_gap=2, takeoff_clearance=1)
    nodes = launch_system(tmp_path, TEST_DOMAIN_ID, "proposed", seed,
                          extra=("--param", "all:takeoff_gap=2", "--param", "all:takeoff_clearance=1"))
    source = resolve_scenarios(None, n_uavs=N_UAVS)[0]
    held = [r.metrics for r in run_batch(source, seed, range(EPISODES), rule)]
    at_once = [r.metrics for r in run_batch(source, seed, range(EPISODES), "proposed")]
    assert held != at_once   # the rule changed the episodes (holds cost ticks)
    for k, (ours, ref) in enumerate(zip(nodes, held)):
        assert ours == ref, f"episode {k}: nodes {ours} != runner {ref}"

"""Operations mode through the nodes (issue 13 item 5): `launcher --operations` gives, per run,
the ops metrics and episode metrics the in-process runner gives for the same stream and seed;
bad operations options are refused in one line naming the field, nothing started."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from sim_world.core.scenario_io import default_scenario
from test_parity import EPISODES, launch_system
from uav_crowd_eval.operations import OPS_DEFAULTS, operations_scenario
from uav_crowd_eval.runner import run_batch

N_UAVS, RATE, DURATION, SEED = 3, 0.08, 60, 31
# noisy UAVs on small batteries: they stray from their way, turn back and hand tasks back
# (issue 29); seed 33 hands back 3 tasks in its first run
TURNING_BACK = {"unreliable_ratio": 1.0, "unreliable_action_noise": 0.6, "energy_budget": 40.0}
CASES = [("proposed", SEED, {}), ("centralized_ppo", SEED, {}), ("proposed", 33, TURNING_BACK)]


@pytest.mark.slow
@pytest.mark.parametrize("method, seed, over", CASES, ids=["proposed", "centralized_ppo", "turning_back"])
def test_operations_through_the_nodes_equal_the_runner(tmp_path, method, seed, over):
    from conftest import TEST_DOMAIN_ID
    from sim_world.core.scenario_io import save_scenario

    extra = ["--operations", "--rate", str(RATE), "--duration", str(DURATION)]
    base = default_scenario().replace(n_uavs=N_UAVS, **{**OPS_DEFAULTS, **over})
    scenario = save_scenario(base, tmp_path / "ops.yaml") if over else None
    nodes = launch_system(tmp_path, TEST_DOMAIN_ID, method, seed, scenario, n_uavs=N_UAVS, extra=extra)
    lines = [json.loads(x) for x in (tmp_path / f"{method}-{seed}.operations.jsonl").read_text().splitlines()]
    sc = operations_scenario(base, RATE, DURATION)
    runner = run_batch(sc, seed, range(EPISODES), method)
    assert len(nodes) == len(lines) == EPISODES
    assert sum(r.ops.arrived for r in runner) > EPISODES and sum(r.ops.delivered for r in runner) > 0
    if over:   # the case is what it says: tasks handed back, none lost to energy with a task
        assert sum(r.ops.handbacks for r in runner) > 0
        assert not any(e["kind"] == "out_of_energy" for r in runner for e in r.events)
    for k, (ours, line, ref) in enumerate(zip(nodes, lines, runner)):
        assert (line.pop("episode"), line.pop("seed"), line.pop("method")) == (k, seed, method)
        assert line == json.loads(json.dumps(ref.ops.to_dict())), f"run {k}: nodes {line} != runner {ref.ops}"
        assert ours == ref.metrics, f"run {k}: nodes {ours} != runner {ref.metrics}"
        assert ref.t_end == DURATION


def _walled_in(tmp_path) -> list:
    """--scenario with a recharge point on a blocked cell of run 0's map (seed 0)."""
    import numpy as np
    import yaml
    from sim_world.core.scenario import sample_episode
    from sim_world.core.scenario_io import save_scenario

    sc = operations_scenario(default_scenario().replace(n_uavs=2, **OPS_DEFAULTS), RATE, DURATION)
    wall = np.argwhere(sample_episode(sc, 0, 0).grid.blocked())[0]
    path = save_scenario(sc, tmp_path / "walled.yaml")
    d = yaml.safe_load(path.read_text())
    d["operations"]["recharge_points"] = [[int(wall[0]), int(wall[1])]]
    path.write_text(yaml.safe_dump(d))
    return ["--scenario", str(path), "--seed", "0"]


@pytest.mark.parametrize("option, field", [(["--rate", "-0.5"], "operations.rate"),
                                           (["--duration", "0"], "operations.duration"),
                                           (["--reserve", "1.0"], "operations.reserve"),
                                           (["--reserve", "-0.1"], "operations.reserve"),
                                           (_walled_in, "operations.recharge_points")])
def test_bad_operations_options_are_refused_in_one_line(tmp_path, option, field):
    option = option(tmp_path) if callable(option) else option
    run = subprocess.run([sys.executable, "-m", "uav_crowd_bringup.launcher", "--operations", *option,
                          "--uavs", "2", "--record", str(tmp_path / "r.mcap")],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2
    said = [x for x in (run.stdout + run.stderr).splitlines() if field in x]
    assert len(said) == 1 and "Traceback" not in run.stderr, run.stdout + run.stderr
    assert not (tmp_path / "r.mcap").exists()

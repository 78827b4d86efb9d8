"""Parity: the multi-node system (every node its own process, over DDS) and the in-process
episode runner give identical per-episode metrics for the same scenario, seed and method."""
from __future__ import annotations

import subprocess
import sys

import pytest

from edge_orchestrator.conversions import metrics_from_msg
from launched import LAPSES, PATIENT
from sim_world.core.scenario_io import resolve_scenarios, save_scenario
from sim_world.recording.replay import iter_messages
from uav_crowd_common import names
from uav_crowd_eval.methods import ALIASES, MAIN_METHODS, METHODS
from uav_crowd_eval.runner import run_batch

N_UAVS = 3
EPISODES = 3
# every method under stress (unreliable participants and dropout), each its own seed; the
# paper's three methods also at nominal settings
CASES = ([(m, k, True) for k, m in enumerate(sorted(set(METHODS) - set(ALIASES)))]
         + [(m, 20 + k, False) for k, m in enumerate(MAIN_METHODS)])


def stressed_scenario(tmp_path):
    base = resolve_scenarios(None, n_uavs=N_UAVS)[0]
    return save_scenario(base.replace(unreliable_ratio=0.4, p_drop=0.5), tmp_path / "stressed.yaml")


def launch_system(tmp_path, domain_id, method, seed, scenario=None, n_uavs=N_UAVS, extra=(),
                  output=None):
    """One launch of the whole system (`extra`: more launcher options); returns the
    EpisodeMetrics it recorded (its output appended to the list `output`, if given)."""
    bag = tmp_path / f"{method}-{seed}.mcap"
    cmd = [sys.executable, "-m", "uav_crowd_bringup.launcher", "--uavs", str(n_uavs), *extra,
           "--episodes", str(EPISODES), "--seed", str(seed), "--method", method,
           "--domain-id", str(domain_id), "--record", str(bag), *PATIENT]
    if scenario:
        cmd += ["--scenario", str(scenario)]
    try:
        run = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    except subprocess.TimeoutExpired as err:
        out = err.stdout.decode() if isinstance(err.stdout, bytes) else (err.stdout or "")
        raise AssertionError(f"the launch did not finish in 240 s; its output ended:\n{out[-6000:]}") from None
    assert run.returncode == 0, run.stdout[-4000:]
    if output is not None:
        output.append(run.stdout)
    for lapse in LAPSES:
        said = [line for line in run.stdout.splitlines() if lapse in line]
        assert not said, f"{lapse!r}:\n" + "\n".join(said[:10])
    return [metrics_from_msg(msg) for _t, _type, msg, _ in iter_messages(str(bag), [names.ORCH_METRICS])]


@pytest.mark.slow
@pytest.mark.parametrize("method,seed,stressed", CASES,
                         ids=[f"{m}-{'stressed' if st else 'nominal'}" for m, _, st in CASES])
def test_multi_node_run_equals_in_process_runner(tmp_path, method, seed, stressed):
    from conftest import TEST_DOMAIN_ID

    scenario = stressed_scenario(tmp_path) if stressed else None
    nodes = launch_system(tmp_path, TEST_DOMAIN_ID, method, seed, scenario)
    source = resolve_scenarios(scenario, n_uavs=N_UAVS)[0]
    batch = [r.metrics for r in run_batch(source, seed, range(EPISODES), method)]
    assert len(nodes) == EPISODES
    for k, (ours, ref) in enumerate(zip(nodes, batch)):
        assert ours == ref, f"episode {k}: nodes {ours} != runner {ref}"

"""`launch --campaign K` (issue 13): the launched nodes fly the campaign the in-process runner
flies (uav_crowd_eval.campaign), episode for episode and rep for rep; a restarted
orchestrator resumes from its ledger, and refuses a tampered or foreign one."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from edge_orchestrator.conversions import metrics_from_msg
from launched import PATIENT
from edge_orchestrator.core.credentials import CredentialAuthority
from edge_orchestrator.core.enrolment import secret_from
from edge_orchestrator.core.ledger import Ledger, campaign_genesis, verify
from sim_world.core.campaign import campaign_id
from sim_world.core.scenario_io import resolve_scenarios, save_scenario
from sim_world.recording.replay import iter_messages
from uav_crowd_bringup.keystore_cli import create_system_keystore
from uav_crowd_common import names
from uav_crowd_common.names import agent_name
from uav_crowd_common.security.keystore import Keystore
from uav_crowd_eval.campaign import run_campaign
from uav_crowd_eval.methods import CAMPAIGN_PROPOSED

N_UAVS, K, SEED = 3, 3, 7


def _scenario(tmp_path):
    base = resolve_scenarios(None, n_uavs=N_UAVS)[0]
    return save_scenario(base.replace(unreliable_ratio=0.4, p_drop=0.3), tmp_path / "campaign.yaml")


def _launch(tmp_path, name, scenario, *extra, ok=True):
    from conftest import TEST_DOMAIN_ID

    cmd = [sys.executable, "-m", "uav_crowd_bringup.launcher", "--uavs", str(N_UAVS),
           "--seed", str(SEED), "--scenario", str(scenario), "--domain-id", str(TEST_DOMAIN_ID),
           "--record", str(tmp_path / f"{name}.mcap"), "--no-viz",
           *PATIENT, *extra]
    try:
        run = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    except subprocess.TimeoutExpired as err:
        out = err.stdout.decode() if isinstance(err.stdout, bytes) else (err.stdout or "")
        raise AssertionError(f"the launch did not finish in 300 s:\n{out[-6000:]}") from None
    assert (run.returncode == 0) == ok, run.stdout[-4000:]
    return run.stdout


def _metrics(bag):
    return [metrics_from_msg(m) for _t, _type, m, _ in iter_messages(str(bag), [names.ORCH_METRICS])]


def _final_rep(ledger: Ledger, pool) -> list:
    """rep_i where the ledger ends (a UAV never settled keeps its declared prior)."""
    reps = ledger.reps()
    return [reps[agent_name(i)][0] if agent_name(i) in reps else float(pool.declared_prior[i])
            for i in range(pool.n_uavs)]


def _genesis(keystore, source) -> str:
    secret = secret_from(Keystore(str(keystore), names.NODE_ORCHESTRATOR))
    return campaign_genesis(CredentialAuthority(secret).bind(campaign_id(source, SEED)))


@pytest.mark.slow
def test_a_launched_campaign_equals_the_runners_and_a_restart_resumes_from_its_ledger(tmp_path):
    scenario = _scenario(tmp_path)
    source = resolve_scenarios(scenario, n_uavs=N_UAVS)[0]
    ref = run_campaign(source, SEED, K, CAMPAIGN_PROPOSED)
    assert (ref.rep[K] != ref.rep[0]).sum() >= 2, "the campaign learns nothing: a weak test"
    keystore = tmp_path / "keys"
    create_system_keystore(str(keystore), N_UAVS)
    ks = ("--keystore", str(keystore))

    # one launch of K episodes: metrics per episode and rep where its ledger ends
    _launch(tmp_path, "whole", scenario, "--campaign", str(K), *ks)
    nodes = _metrics(tmp_path / "whole.mcap")
    assert len(nodes) == K
    for k, (ours, theirs) in enumerate(zip(nodes, ref.episodes)):
        assert ours == theirs.metrics, f"episode {k}: nodes {ours} != runner {theirs.metrics}"
    genesis = _genesis(keystore, source)
    whole = str(tmp_path / "whole.ledger.jsonl")
    assert verify(whole, genesis).ok
    assert _final_rep(Ledger(whole, genesis), ref.pool) == list(ref.rep[K])

    # the same campaign in two launches: the second orchestrator starts from the ledger
    ledger = str(tmp_path / "split.ledger.jsonl")
    _launch(tmp_path, "first", scenario, "--campaign", str(K - 1), "--ledger", ledger, *ks)
    out = _launch(tmp_path, "rest", scenario, "--campaign", "1", "--ledger", ledger,
                  "--param", f"world:first_episode={K - 1}", *ks)
    assert "entries verified" in out
    assert _metrics(tmp_path / "rest.mcap") == [ref.episodes[K - 1].metrics]
    assert _final_rep(Ledger(ledger, genesis), ref.pool) == list(ref.rep[K])

    # a tampered ledger: the orchestrator refuses to start, naming the first bad entry
    lines = open(ledger, encoding="utf-8").read().splitlines()
    entry = json.loads(lines[1])
    entry["rep"] = 1.0
    lines[1] = json.dumps(entry, sort_keys=True, separators=(",", ":"))
    open(ledger, "w", encoding="utf-8").write("\n".join(lines) + "\n")
    out = _launch(tmp_path, "tampered", scenario, "--campaign", "1", "--ledger", ledger, *ks, ok=False)
    assert "ledger_path:" in out and "line 2 (seq 1): entry edited" in out, out[-3000:]

    # the ledger of this campaign, with another seed or another operator secret: refused at line 1
    other = tmp_path / "other_keys"
    create_system_keystore(str(other), N_UAVS)
    out = _launch(tmp_path, "foreign", scenario, "--campaign", "1", "--ledger", whole,
                  "--keystore", str(other), ok=False)
    assert "line 1 (seq 0): another campaign's ledger" in out, out[-3000:]


@pytest.mark.parametrize("option,field", [(("--uavs", "0"), "--uavs 0"),
                                          (("--campaign", "-2"), "--campaign -2"),
                                          (("--episodes", "5"), "--episodes 5"),
                                          (("--campaign-over-declare", "2"), "--campaign-over-declare"),
                                          (("--method", "oracle"), "--method oracle")])
def test_a_bad_campaign_is_refused_in_one_line_naming_the_option(tmp_path, option, field):
    cmd = [sys.executable, "-m", "uav_crowd_bringup.launcher", "--campaign", "3", *option]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert run.returncode == 2, run.stdout + run.stderr
    said = [line for line in (run.stdout + run.stderr).splitlines() if field in line]
    assert said and "Traceback" not in run.stderr, run.stdout + run.stderr


def test_a_campaign_without_tasks_is_refused_naming_the_field(tmp_path):
    bad = tmp_path / "no_tasks.yaml"
    text = open(_scenario(tmp_path), encoding="utf-8").read()
    bad.write_text("\n".join("n_tasks: 0" if line.startswith("n_tasks:") else line
                             for line in text.splitlines()) + "\n")
    cmd = [sys.executable, "-m", "uav_crowd_bringup.launcher", "--campaign", "3", "--uavs", "3",
           "--scenario", str(bad)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "n_tasks" in run.stdout + run.stderr, run.stdout + run.stderr


def test_the_nodes_draw_the_runners_campaign_episodes():
    import numpy as np

    from sim_world.core.campaign import (EpisodeSource, PoolOptions, campaign_episode, draw_pool,
                                         options_text)
    from sim_world.core.scenario import sample_episode

    cfg = resolve_scenarios(None, n_uavs=4)[0].replace(unreliable_ratio=0.5)
    options = PoolOptions(failure=(0.2, 0.6), over_declare=0.5)
    ours = EpisodeSource([cfg], 5, options_text(options)).episode(2)
    ref = campaign_episode(cfg, draw_pool(cfg, 5, options), 2)
    assert ours.uavs == ref.uavs and ours.tasks == ref.tasks
    assert np.array_equal(ours.delivery_failure, ref.delivery_failure)
    assert np.array_equal(ours.grid.blocked(), ref.grid.blocked())
    plain = EpisodeSource([cfg], 5).episode(2)   # no campaign: the episode's own draws
    assert plain.uavs == sample_episode(cfg, 5, 2).uavs != ours.uavs
    for text, why in (("{", "campaign: not a JSON"), ('{"truth": 1}', "campaign: must be"),
                      ('{"over_declare": 3}', "over_declare")):
        with pytest.raises(ValueError, match=why):
            EpisodeSource([cfg], 5, text)
    with pytest.raises(ValueError, match="campaign: a campaign flies one scenario"):
        EpisodeSource([cfg, cfg], 5, "{}")

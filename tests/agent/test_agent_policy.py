"""Checkpoints: save/load round trip, shipped names, batch act() == per-row act()."""
import json

import numpy as np
import pytest
import torch

from sim_world.core.observation import OBS_DIM
from uav_agent.core.networks import build_network
from uav_agent.core.policy import ORACLE_SHIPPED, load_network, load_policy, policy_from_network, save_checkpoint


def _meta(algo, a):
    return {"algo": algo, "action_set": a, "obs_dim": OBS_DIM, "hidden": [16, 16],
            "activation": "tanh" if algo == "ppo" else "relu", "seed": 3}


def _obs(n=64, seed=0):
    return np.random.default_rng(seed).uniform(-1, 1, (n, OBS_DIM)).astype(np.float32)


@pytest.mark.parametrize("algo,a", [("ppo", 4), ("dqn", 8)])
def test_round_trip_gives_identical_actions(tmp_path, algo, a):
    torch.manual_seed(1)
    net = build_network(algo, OBS_DIM, a, (16, 16), _meta(algo, a)["activation"])
    before = policy_from_network(net, _meta(algo, a))
    save_checkpoint(net, _meta(algo, a), tmp_path, "x")
    assert json.loads((tmp_path / "x.json").read_text())["action_set"] == a
    after = load_policy(tmp_path / "x.pt")
    obs = _obs()
    np.testing.assert_array_equal(before.act(obs), after.act(obs))
    # the numpy MLP agrees with the torch network it came from
    head = net.actor if algo == "ppo" else net.q
    with torch.no_grad():
        ref = head(torch.from_numpy(obs)).argmax(1).numpy()
    np.testing.assert_array_equal(after.act(obs), ref)
    assert load_policy(tmp_path / "x.json").act(obs[0]) == after.act(obs[0])


@pytest.mark.parametrize("name", ORACLE_SHIPPED)
def test_shipped_checkpoints_load_by_name(name):
    pol = load_policy(name)
    assert pol.algo == name[:3] and pol.action_set == int(name[3])
    assert pol.n_actions == int(name[3]) and pol.obs_dim == OBS_DIM
    net, meta = load_network(name)
    assert sum(p.numel() for p in net.parameters()) < 1_000_000  # KB-sized checkpoints
    assert meta["steps"] > 0 and "seed" in meta and meta["grid_size"] == 16


@pytest.mark.parametrize("name", ["ppo8_oracle", "dqn4_oracle"])
def test_batch_act_equals_per_row(name):
    pol = load_policy(name)
    obs = _obs(50, seed=7)
    batch = pol.act(obs)
    assert batch.shape == (50,) and batch.dtype == np.int64
    rows = [pol.act(o) for o in obs]
    assert all(isinstance(r, int) for r in rows)
    assert batch.tolist() == rows
    assert ((batch >= 0) & (batch < pol.action_set)).all()


def test_bad_input_raises():
    pol = load_policy("dqn8_oracle")
    with pytest.raises(ValueError, match="obs"):
        pol.act(np.zeros(OBS_DIM - 1))
    with pytest.raises(ValueError, match="policy"):
        load_policy("no_such_policy")

"""The acting heads exported beside the shipped checkpoints (NAME.npz) are exactly the
state_dicts' heads, a stale export is never used, and an agent process needs no torch."""
from __future__ import annotations

import shutil
import subprocess
import sys

import numpy as np
import pytest

from uav_agent.core.policy import CHECKPOINT_DIR, SHIPPED, load_network, load_policy, policy_from_network


@pytest.mark.parametrize("name", SHIPPED)
def test_the_export_is_the_state_dicts_head(name):
    exported = load_policy(name)
    from_torch = policy_from_network(*load_network(name))
    assert len(exported.layers) == len(from_torch.layers) == 3
    for (w, b), (w2, b2) in zip(exported.layers, from_torch.layers):
        assert np.array_equal(w, w2) and np.array_equal(b, b2)
    obs = np.random.default_rng(0).normal(size=(256, exported.obs_dim)).astype(np.float32)
    assert np.array_equal(exported.act(obs), from_torch.act(obs))


def test_a_stale_export_is_ignored(tmp_path):
    for ext in ("pt", "json"):
        shutil.copy(CHECKPOINT_DIR / f"ppo4_oracle.{ext}", tmp_path / f"mine.{ext}")
    shutil.copy(CHECKPOINT_DIR / "dqn4_oracle.npz", tmp_path / "mine.npz")   # exported from another .pt
    loaded = load_policy(tmp_path / "mine.pt")
    reference = policy_from_network(*load_network("ppo4_oracle"))
    assert all(np.array_equal(w, w2) for (w, _), (w2, _) in zip(loaded.layers, reference.layers))


def test_an_agent_process_never_imports_torch():
    code = ("import sys; from uav_agent.node import AgentNode; from uav_agent.core.policy import load_policy; "
            "[load_policy(n) for n in ('ppo4_oracle', 'ppo8_oracle', 'dqn4_oracle', 'dqn8_oracle')]; print('torch' in sys.modules)")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "False"

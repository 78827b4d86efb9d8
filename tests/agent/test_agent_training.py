"""Short PPO/DQN runs: they run, log sane rows, and are deterministic for a seed."""
import numpy as np
import pytest

from sim_world.core.config import ScenarioConfig
from uav_agent.core.dqn import DQNConfig, ReplayBuffer, epsilon, train_dqn
from uav_agent.core.envs import TrainEnv
from uav_agent.core.ppo import PPOConfig, gae, train_ppo

SMALL = ScenarioConfig(grid_size=8, obstacle_density=0.1, n_uavs=1, action_set=4, t_max=40,
                       start_mode="random")


def _ppo(seed, source=SMALL):
    cfg = PPOConfig(n_envs=8, rollout=16, total_steps=8 * 16 * 6, pool_size=16, hidden=(16, 16), seed=seed)
    return train_ppo(source, cfg)


def _dqn(seed):
    cfg = DQNConfig(n_envs=8, total_steps=1200, learning_starts=200, batch_size=32, pool_size=16,
                    log_every=200, target_every=20, hidden=(16, 16), seed=seed)
    return train_dqn(SMALL, cfg)


def _weights(net):
    return [p.detach().numpy().copy() for p in net.parameters()]


@pytest.mark.parametrize("trainer", [_ppo, _dqn])
def test_training_is_deterministic_for_a_seed(trainer):
    (n1, h1), (n2, h2) = trainer(5), trainer(5)
    assert len(h1) >= 5
    drop = lambda h: [{k: v for k, v in r.items() if k != "wall_s"} for r in h]  # noqa: E731
    assert repr(drop(h1)) == repr(drop(h2))  # repr: nan == nan
    for a, b in zip(_weights(n1), _weights(n2)):
        np.testing.assert_array_equal(a, b)
    n3, _ = trainer(6)
    assert any(not np.array_equal(a, b) for a, b in zip(_weights(n1), _weights(n3)))
    for row in h1:
        assert row["steps"] > 0 and (np.isnan(row["success"]) or 0 <= row["success"] <= 1)


def test_cooperative_ppo_runs_with_several_uavs():
    coop = SMALL.replace(n_uavs=3, start_mode="depot")
    net, hist = _ppo(0, coop)
    assert hist[-1]["steps"] > 0 and hist[-1]["episodes"] >= 0


def test_train_env_masks_arrived_uavs_and_resets():
    env = TrainEnv(SMALL.replace(n_uavs=2, start_mode="depot"), n_envs=4, seed=0, pool_size=8)
    obs = env.reset()
    assert obs.shape == (8, 9 + 3 * 49)   # the local o_t by default
    rng = np.random.default_rng(0)
    seen_done = False
    for _ in range(60):
        obs, r, done, mask, final_obs, timeout, stats = env.step(rng.integers(0, 4, 8))
        assert r.shape == done.shape == mask.shape == (8,)
        assert np.all(r[~mask] == 0)  # a waiting UAV earns nothing
        seen_done |= bool(done.any())
    assert seen_done


def test_gae_matches_hand_computation():
    r = np.array([[1.0], [0.0], [2.0]], np.float32)
    v = np.array([[0.5], [0.2], [0.1]], np.float32)
    d = np.array([[0.0], [1.0], [0.0]], np.float32)
    adv, ret = gae(r, v, d, np.array([0.3], np.float32), gamma=0.9, lam=0.8)
    d2 = 2.0 + 0.9 * 0.3 - 0.1
    d1 = 0.0 - 0.2  # done at t=1 cuts the bootstrap
    d0 = 1.0 + 0.9 * 0.2 - 0.5
    np.testing.assert_allclose(adv[:, 0], [d0 + 0.9 * 0.8 * d1, d1, d2], rtol=1e-6)
    np.testing.assert_allclose(ret, adv + v)


def test_replay_buffer_wraps_and_epsilon_anneals():
    buf = ReplayBuffer(5, 2)
    for k in range(3):
        buf.add(np.full((2, 2), k), np.array([k, k]), np.zeros(2), np.zeros((2, 2)), np.zeros(2))
    assert len(buf) == 5 and buf.full
    assert set(buf.act.tolist()) == {0, 1, 2}
    cfg = DQNConfig(total_steps=1000, eps_fraction=0.5)
    assert epsilon(cfg, 0) == cfg.eps_start and epsilon(cfg, 500) == epsilon(cfg, 900) == cfg.eps_end

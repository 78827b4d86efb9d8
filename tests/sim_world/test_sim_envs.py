"""Gymnasium and PettingZoo faces pass their checkers; pictures are drawn."""
import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

from sim_world.core.config import ScenarioConfig
from sim_world.core.gym_env import UavNavEnv, register_envs
from sim_world.core.pettingzoo_env import UavCrowdParallelEnv
from sim_world.core.render import save_png
from sim_world.core.scenario import sample_episode
from sim_world.registration import ENV_IDS


def test_gym_env_passes_checker_both_action_sets():
    for env_id in register_envs():
        env = gym.make(env_id, render_mode="rgb_array")
        check_env(env.unwrapped, skip_render_check=False)
        assert env.action_space.n == ENV_IDS[env_id][0]


def test_gym_env_seeded_and_runs_to_an_end():
    env = UavNavEnv(render_mode="rgb_array")
    o1, _ = env.reset(seed=3)
    o2, _ = UavNavEnv().reset(seed=3)
    assert np.array_equal(o1, o2)
    for _ in range(300):
        _, r, term, trunc, info = env.step(env.action_space.sample())
        if term or trunc:
            break
    assert term or trunc
    img = env.render()
    assert img.dtype == np.uint8 and img.shape == (16 * 12, 16 * 12, 3)


def test_pettingzoo_parallel_api():
    env = UavCrowdParallelEnv(ScenarioConfig(t_max=40), render_mode="rgb_array")
    parallel_api_test(env, num_cycles=60)
    obs, _ = env.reset(seed=1)
    assert set(obs) == {f"uav_{i}" for i in range(5)} and env.render().shape[2] == 3


def test_png_figure(tmp_path):
    spec = sample_episode(ScenarioConfig(region_radius=2.0, restricted_zones=1), 0, 0)
    traj = [np.array([spec.starts[i], spec.starts[i] + 1]) for i in range(spec.n_uavs)]
    path = save_png(spec, tmp_path / "fig.png", traj)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 5000

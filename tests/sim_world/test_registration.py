"""Registered like other env packages: gym ids on `import sim_world`, local-observation ids,
and the PettingZoo module's parallel_env()."""
import subprocess
import sys

import numpy as np
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test

from sim_world.core.config import ScenarioConfig
from sim_world.core.observation import ObservationSpec, local_obs_dim


def test_import_sim_world_registers_the_ids_in_a_fresh_process():
    code = ("import gymnasium as gym, sim_world\n"
            "e = gym.make('UavCrowd-Nav-v0'); l = gym.make('UavCrowd-NavLocal4-v0')\n"
            "print(e.observation_space.shape[0], l.observation_space.shape[0], l.action_space.n)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["32", str(local_obs_dim(3)), "4"]


def test_local_gym_env_passes_the_checker_and_reads_the_window():
    import gymnasium as gym

    env = gym.make("UavCrowd-NavLocal-v0", obs_radius=2, config=ScenarioConfig(map_family="maze"))
    check_env(env.unwrapped)
    obs, _ = env.reset(seed=4)
    assert obs.shape == (local_obs_dim(2),) and env.unwrapped.obs_spec == ObservationSpec("local", 2, 8)
    spec = env.unwrapped.world.specs[0]
    x, y = spec.starts[0]
    blocked = obs[9:9 + 25].reshape(5, 5)
    pad = np.ones((spec.grid.size + 4,) * 2, bool)
    pad[2:-2, 2:-2] = spec.grid.blocked()
    assert np.array_equal(blocked, pad[x:x + 5, y:y + 5])


def test_pettingzoo_module_parallel_env_and_aec_env():
    from sim_world import uav_crowd_v0

    par = uav_crowd_v0.parallel_env(config=ScenarioConfig(t_max=30), obs_mode="local")
    parallel_api_test(par, num_cycles=40)
    obs, _ = par.reset(seed=2)
    assert {o.shape for o in obs.values()} == {(local_obs_dim(3),)}
    api_test(uav_crowd_v0.env(config=ScenarioConfig(t_max=20)), num_cycles=30)

"""The PettingZoo module of the world, shaped as PettingZoo's own env modules are:
`from sim_world import uav_crowd_v1; env = uav_crowd_v1.parallel_env()` flies the paper's o_t
(the `local` window); `obs_mode="bfs_oracle"` gives the oracle observation.

Keyword arguments go to UavCrowdParallelEnv (config, action_set, reward_weights,
render_mode, obs_mode, obs_radius); env() is the AEC form of the same env.
"""
from __future__ import annotations

from .core.pettingzoo_env import UavCrowdParallelEnv


def parallel_env(**kwargs) -> UavCrowdParallelEnv:
    return UavCrowdParallelEnv(**kwargs)


def env(**kwargs):
    from pettingzoo.utils.conversions import parallel_to_aec

    return parallel_to_aec(parallel_env(**kwargs))

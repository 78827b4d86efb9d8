"""The first PettingZoo module of the world, kept with its meaning: its default observation is
the `bfs_oracle` (the whole-map BFS progress). New code imports uav_crowd_v1, whose default is
the paper's o_t (`local`); this one differs from it only in that default and its name.
"""
from __future__ import annotations

from . import uav_crowd_v1


def parallel_env(**kwargs):
    env = uav_crowd_v1.parallel_env(**{"obs_mode": "bfs_oracle", **kwargs})
    env.metadata = {**env.metadata, "name": "uav_crowd_v0"}
    return env


def env(**kwargs):
    from pettingzoo.utils.conversions import parallel_to_aec

    return parallel_to_aec(parallel_env(**kwargs))

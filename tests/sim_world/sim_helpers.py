"""Hand-made episodes for the sim_world tests."""
from __future__ import annotations

import numpy as np

from sim_world.core.config import ScenarioConfig
from sim_world.core.grid_map import GridMap
from sim_world.core.scenario import FixedMap, Task, UavProfile, sample_episode


def make_spec(size=8, obstacles=(), starts=((0, 0),), goal=(7, 7), radius=0.0, restricted=(),
              restricted_mode="hard", energy=(1000.0,), seed=0, episode=0, **config):
    """An EpisodeSpec on a fixed map; energy: capacity per UAV in move units."""
    n = len(starts)
    cfg = ScenarioConfig(grid_size=size, n_uavs=n, n_tasks=1, obstacle_count=len(obstacles),
                         restricted_mode=restricted_mode, region_radius=radius, seed=seed, **config)
    grid = GridMap.from_cells(size, obstacles, restricted, restricted_mode, goal, radius)
    energy = tuple(energy) * n if len(energy) == 1 else tuple(energy)
    uavs = tuple(UavProfile(i, "public", 1.0, float(energy[i]), 0.9) for i in range(n))
    fm = FixedMap(cfg, grid, np.array(starts), (Task(0, tuple(goal), 1.0, 1.0, 100, 1.0),), uavs)
    return sample_episode(fm, seed, episode)

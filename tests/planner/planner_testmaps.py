"""Small local map generator for the planner tests (uniform random obstacles)."""
from __future__ import annotations

import numpy as np

from planner_node.core.cost import CostGrid, CostWeights
from planner_node.core.paths import reachable
from sim_world.core.grid_map import GridMap


def random_case(size: int, seed: int, density: float = 0.15, restricted=None, mode="hard",
                action_set: int = 8):
    """(GridMap, start, goal): start and goal free and connected, >= size/2 apart."""
    rng = np.random.default_rng(seed)
    while True:
        obs = rng.random((size, size)) < density
        zone = np.zeros_like(obs) if restricted is None else restricted(rng, size) & ~obs
        gm = GridMap(size=size, obstacles=obs, restricted=zone, restricted_mode=mode)
        cg = CostGrid(gm, CostWeights(), action_set)
        free = np.argwhere(~cg.blocked)
        for _ in range(20):
            s, g = free[rng.integers(len(free), size=2)]
            if max(abs(s - g)) >= size // 2 and reachable(cg, cg.flat(s), cg.flat(g)):
                return gm, (int(s[0]), int(s[1])), (int(g[0]), int(g[1]))


def empty_map(size: int, obstacles=(), restricted=(), mode="hard") -> GridMap:
    obs = np.zeros((size, size), dtype=bool)
    zone = np.zeros((size, size), dtype=bool)
    for c in obstacles:
        obs[c] = True
    for c in restricted:
        zone[c] = True
    return GridMap(size=size, obstacles=obs, restricted=zone, restricted_mode=mode)

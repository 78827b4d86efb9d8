import math

import numpy as np
import pytest

from planner_node.core.astar import astar
from planner_node.core.cost import CostGrid, CostWeights
from planner_testmaps import random_case

W = CostWeights()


def bellman_ford(cg, s):
    """Exact shortest costs by plain relaxation until nothing changes."""
    n = cg.size * cg.size
    d = np.full(n, np.inf)
    d[s] = 0.0
    for _ in range(n):
        cand = d[:, None] + cg.step
        new = d.copy()
        ok = cg.nbr >= 0
        np.minimum.at(new, cg.nbr[ok], cand[ok])
        if np.array_equal(new, d):
            break
        d = new
    return d


def brute_force(cg, s, t):
    """Cheapest simple path by exhaustive depth-first enumeration (tiny maps only)."""
    nbr, step = cg.lists()
    best = [math.inf]

    def dfs(u, cost, seen):
        if cost >= best[0]:
            return
        if u == t:
            best[0] = cost
            return
        for v, c in zip(nbr[u], step[u]):
            if v >= 0 and v not in seen:
                seen.add(v)
                dfs(v, cost + c, seen)
                seen.remove(v)

    dfs(s, 0.0, {s})
    return best[0]


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("action_set", [4, 8])
def test_astar_matches_bellman_ford(seed, action_set):
    gm, s, g = random_case(12, seed, restricted=lambda r, n: r.random((n, n)) < 0.1, mode="penalty")
    cg = CostGrid(gm, W, action_set)
    res = astar(cg, cg.flat(s), cg.flat(g))
    d = bellman_ford(cg, cg.flat(s))
    assert res.complete
    if np.isinf(d[cg.flat(g)]):
        assert res.path is None
    else:
        assert res.cost == pytest.approx(d[cg.flat(g)], abs=1e-9)
        assert cg.path_cost_flat(res.path) == pytest.approx(res.cost, abs=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_astar_matches_brute_force_on_tiny_maps(seed):
    gm, s, g = random_case(4, 100 + seed, density=0.2)
    cg = CostGrid(gm, W, 8)
    res = astar(cg, cg.flat(s), cg.flat(g))
    assert res.cost == pytest.approx(brute_force(cg, cg.flat(s), cg.flat(g)), abs=1e-9)
    assert res.expansions > 0


def test_lower_bound_is_admissible():
    gm, s, g = random_case(12, 3)
    cg = CostGrid(gm, W, 8)
    to_goal = np.full(cg.size * cg.size, np.inf)  # exact cost from each cell to g
    to_goal[cg.flat(g)] = 0.0
    ok = cg.nbr >= 0
    for _ in range(cg.size * cg.size):
        via = np.where(ok, cg.step + to_goal[np.maximum(cg.nbr, 0)], np.inf).min(axis=1)
        new = np.minimum(to_goal, via)
        if np.array_equal(new, to_goal):
            break
        to_goal = new
    h = cg.lower_bound(g)
    finite = np.isfinite(to_goal)
    assert finite.sum() > 10
    assert np.all(h[finite] <= to_goal[finite] + 1e-9)
    assert h[cg.flat(g)] == 0.0

import time

import numpy as np
import pytest

from planner_node.core.cost import CostWeights, route_cost, validate_path
from planner_node.core.plan import plan_route
from planner_testmaps import empty_map, random_case

ALGS = ["GA", "ACO", "GA_ACO", "ASTAR"]


def zones(rng, n):
    z = np.zeros((n, n), bool)
    x, y = rng.integers(0, n - 3, size=2)
    z[x : x + 3, y : y + 3] = True
    return z


@pytest.mark.parametrize("mode", ["hard", "penalty"])
@pytest.mark.parametrize("action_set", [4, 8])
@pytest.mark.parametrize("seed", range(3))
def test_every_algorithm_gives_valid_route_no_better_than_astar(seed, action_set, mode):
    gm, s, g = random_case(12, seed, restricted=zones, mode=mode, action_set=action_set)
    ref = plan_route(gm, s, g, "ASTAR", action_set=action_set, seed=seed)
    assert ref.success and ref.proven_optimal
    for alg in ALGS:
        r = plan_route(gm, s, g, alg, action_set=action_set, seed=seed)
        assert r.success, r.message
        assert validate_path(r.path, gm, s, g, action_set) == (True, "ok")
        assert r.cost == route_cost(r.path, gm, CostWeights(), action_set)
        assert r.cost.J >= ref.cost.J - 1e-9
        assert r.algorithm == alg and r.iterations > 0
        if mode == "hard":
            assert r.cost.N_Z == 0


def test_same_seed_same_route_and_other_seed_may_differ():
    gm, s, g = random_case(16, 11)
    for alg in ["GA", "ACO", "GA_ACO"]:
        a = plan_route(gm, s, g, alg, seed=5)
        b = plan_route(gm, s, g, alg, seed=5)
        assert a.path == b.path and a.cost == b.cost and a.iterations == b.iterations


def test_proven_optimal_only_when_known():
    gm = empty_map(8)
    r = plan_route(gm, (0, 0), (7, 7), "GA")  # straight diagonal meets the lower bound
    assert r.success and r.proven_optimal and r.cost.L == 7
    gm, s, g = random_case(16, 4)
    res = [plan_route(gm, s, g, a) for a in ["GA", "ACO", "GA_ACO"]]
    ref = plan_route(gm, s, g, "ASTAR")
    assert ref.proven_optimal
    for r in res:
        assert not r.proven_optimal or abs(r.cost.J - ref.cost.J) < 1e-9


def walled():
    obs = np.zeros((8, 8), bool)
    obs[4, :] = True  # a wall cuts the map in two
    return empty_map(8, obstacles=[tuple(c) for c in np.argwhere(obs)], restricted=[(1, 1)])


BAD = [
    (dict(start=(-1, 0)), "start (-1, 0) is off the 8x8 grid"),
    (dict(goal=(0, 8)), "goal (0, 8) is off the 8x8 grid"),
    (dict(start=(4, 2)), "start (4, 2) is inside an obstacle"),
    (dict(goal=(4, 7)), "goal (4, 7) is inside an obstacle"),
    (dict(start=(1, 1)), "start (1, 1) is inside a hard restricted zone"),
    (dict(goal=(1, 1)), "goal (1, 1) is inside a hard restricted zone"),
    (dict(goal=(6, 6)), "no route from start (0, 0) to goal (6, 6)"),
    (dict(algorithm="DIJKSTRA"), "unknown algorithm 'DIJKSTRA'"),
    (dict(time_budget_s=0.0), "time_budget_s must be"),
    (dict(time_budget_s=float("nan")), "time_budget_s must be"),
    (dict(time_budget_s="fast"), "time_budget_s must be"),
    (dict(action_set=6), "action_set must be 4 or 8"),
    (dict(seed=-3), "seed must be an integer"),
    (dict(start="a"), "start must be an (x, y) pair"),
    (dict(start=(0.5, 1)), "start must be an (x, y) pair"),
    (dict(weights="heavy"), "weights must be a CostWeights"),
]


@pytest.mark.parametrize("alg", ALGS)
@pytest.mark.parametrize("change,msg", BAD)
def test_bad_input_gives_failure_with_reason(change, msg, alg):
    args = dict(start=(0, 0), goal=(2, 5), algorithm=alg, time_budget_s=1.0, seed=0)
    args.update(change)
    r = plan_route(walled(), **args)
    assert not r.success and msg in r.message and r.path == []


def test_bad_map_gives_failure():
    r = plan_route("not a map", (0, 0), (1, 1), "GA")
    assert not r.success and "grid_map must be a GridMap" in r.message


def test_start_equals_goal():
    r = plan_route(walled(), (0, 0), (0, 0), "GA_ACO")
    assert r.success and r.path == [(0, 0)] and r.cost.J == 0.0 and r.proven_optimal


@pytest.mark.parametrize("alg", ALGS)
def test_tiny_budget_returns_promptly_with_a_valid_route(alg):
    gm, s, g = random_case(32, 8)
    t = time.perf_counter()
    r = plan_route(gm, s, g, alg, time_budget_s=1e-6)
    assert time.perf_counter() - t < 0.5
    assert r.success, r.message
    assert validate_path(r.path, gm, s, g, 8) == (True, "ok")
    if alg != "ASTAR":
        assert "time budget ran out" in r.message


def test_budget_is_kept_with_huge_search_settings():
    from planner_node.core.aco import ACOParams
    from planner_node.core.ga import GAParams
    gm, s, g = random_case(32, 9)
    budget = 0.15
    big_ga = GAParams(pop_size=200, max_generations=10**6, patience=10**6)
    big_aco = ACOParams(n_ants=200, max_iters=10**6, patience=10**6)
    for alg in ["GA", "ACO", "GA_ACO"]:
        t = time.perf_counter()
        r = plan_route(gm, s, g, alg, time_budget_s=budget, ga_params=big_ga, aco_params=big_aco)
        took = time.perf_counter() - t
        assert r.success and took < budget + 0.15, (alg, took)
        assert validate_path(r.path, gm, s, g, 8) == (True, "ok")

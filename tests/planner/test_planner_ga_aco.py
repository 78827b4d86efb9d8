import numpy as np
import pytest

from planner_node.core.aco import (ACOParams, aco, ant_walks, desirability, edge_weights,
                                   path_edges, pheromone_update, sample_moves,
                                   transition_probabilities)
from planner_node.core.cost import CostGrid, CostWeights
from planner_node.core.ga import (GAParams, crossover, fitness, ga, initial_population,
                                  mutate)
from planner_node.core.paths import remove_loops, repair
from planner_testmaps import random_case

W = CostWeights()


def is_valid(cg, path, s, t):
    if path[0] != s or path[-1] != t or len(set(path)) != len(path):
        return False
    nbr, _ = cg.lists()
    return all(v in nbr[u] for u, v in zip(path, path[1:]))


def test_remove_loops_cuts_cycles():
    assert remove_loops([1, 2, 3, 2, 4, 5, 1, 6]) == [1, 6]
    assert remove_loops([1, 2, 3]) == [1, 2, 3]


@pytest.mark.parametrize("seed", range(4))
def test_every_ga_child_is_valid_after_repair(seed):
    gm, s, g = random_case(14, seed)
    cg = CostGrid(gm, W, 8)
    S, G = cg.flat(s), cg.flat(g)
    rng = np.random.default_rng(seed)
    pop = initial_population(cg, S, G, 16, rng, beta=2.0)
    assert pop and all(is_valid(cg, p, S, G) for p in pop)
    for _ in range(200):
        a, b = pop[int(rng.integers(len(pop)))], pop[int(rng.integers(len(pop)))]
        child = crossover(a, b, rng)
        assert is_valid(cg, child, S, G)
        child = mutate(cg, child, rng, span=6, radius=2)
        assert is_valid(cg, child, S, G)
    # repair also bridges gaps: drop the middle of a path
    p = pop[0]
    if len(p) > 6:
        fixed = repair(cg, p[:2] + p[-2:])
        assert is_valid(cg, fixed, S, G)


def test_ga_returns_sorted_elites_and_fitness_is_minus_J():
    gm, s, g = random_case(12, 5)
    cg = CostGrid(gm, W, 8)
    res = ga(cg, cg.flat(s), cg.flat(g), np.random.default_rng(0), GAParams(elite_k=4))
    costs = [J for J, _ in res.elites]
    assert len(res.elites) >= 1 and costs == sorted(costs) and costs[0] == res.cost
    assert all(cg.path_cost_flat(p) == pytest.approx(J) for J, p in res.elites)
    assert fitness(3.5) == -3.5


def test_transition_probabilities_match_eq8_hand_case():
    tau = np.array([1.0, 2.0, 0.5, 4.0])
    eta = np.array([0.5, 0.25, 1.0, 0.1])
    allowed = np.array([True, True, True, False])
    alpha, beta = 1.0, 2.0
    p = transition_probabilities(tau, eta, allowed, alpha, beta)
    # numerators: 1*0.25 = 0.25, 2*0.0625 = 0.125, 0.5*1 = 0.5, excluded -> 0; sum 0.875
    assert p == pytest.approx([0.25 / 0.875, 0.125 / 0.875, 0.5 / 0.875, 0.0])
    assert p.sum() == pytest.approx(1.0)
    none = transition_probabilities(tau, eta, np.zeros(4, bool), alpha, beta)
    assert none.sum() == 0.0


def test_transition_rows_sum_to_one_on_a_map_and_sampling_follows_them():
    gm, s, g = random_case(10, 2)
    cg = CostGrid(gm, W, 8)
    eta = desirability(cg, cg.flat(g))
    tau = np.random.default_rng(1).uniform(0.1, 3.0, cg.nbr.shape)
    p = transition_probabilities(tau, eta, cg.nbr >= 0, 1.5, 3.0)
    rows = p.sum(axis=1)
    has = (cg.nbr >= 0).any(axis=1)
    assert np.allclose(rows[has], 1.0) and np.all(p[cg.nbr < 0] == 0)
    u = cg.flat(s)
    w = np.repeat(edge_weights(tau, eta, 1.5, 3.0)[u : u + 1] * (cg.nbr[u] >= 0), 40000, axis=0)
    a, alive = sample_moves(w, np.random.default_rng(3))
    freq = np.bincount(a, minlength=8) / len(a)
    assert alive.all() and np.allclose(freq, p[u], atol=0.01)


def test_pheromone_update_matches_eq9():
    tau = np.full((4, 2), 2.0)
    edges = [(np.array([0, 1]), np.array([1, 0])), (np.array([1, 3]), np.array([0, 1]))]
    new = pheromone_update(tau, edges, [4.0, 8.0], rho=0.25, Q=2.0)
    expect = 0.75 * tau
    expect[0, 1] += 2.0 / 4.0
    expect[1, 0] += 2.0 / 4.0 + 2.0 / 8.0
    expect[3, 1] += 2.0 / 8.0
    assert new == pytest.approx(expect)
    assert tau[0, 0] == 2.0  # input untouched


def test_aco_seeded_by_ga_elites_deposits_on_their_edges():
    gm, s, g = random_case(12, 7)
    cg = CostGrid(gm, W, 8)
    S, G = cg.flat(s), cg.flat(g)
    gres = ga(cg, S, G, np.random.default_rng(0), GAParams(max_generations=3))
    P = ACOParams(max_iters=0)
    res = aco(cg, S, G, np.random.default_rng(0), P, gres.elites)
    u, a = path_edges(cg, gres.elites[0][1])
    assert np.all(res.tau[u, a] > P.tau0 * (1 - P.rho))  # deposited on
    off = np.ones(cg.nbr.shape, bool)
    for _, p in gres.elites:
        uu, aa = path_edges(cg, p)
        off[uu, aa] = False
    assert np.allclose(res.tau[off], max(P.tau_min, P.tau0 * (1 - P.rho)))
    assert res.cost == gres.elites[0][0]


def test_ant_walks_reach_goal_with_valid_paths():
    gm, s, g = random_case(12, 9)
    cg = CostGrid(gm, W, 8)
    S, G = cg.flat(s), cg.flat(g)
    w = edge_weights(np.ones(cg.nbr.shape), desirability(cg, G), 1.0, 3.0)
    ants = ant_walks(cg, S, G, w, 32, np.random.default_rng(0), 60)
    assert len(ants) > 16
    for J, p in ants:
        assert is_valid(cg, p, S, G) and J == pytest.approx(cg.path_cost_flat(p))

"""Genetic algorithm over grid paths (Algorithm 2, steps 2-5), fitness F = -J of Eq. (7).

Individuals are flat-index paths from start to goal. The first population comes from
randomised walks biased by the octile distance to the goal (no pheromone yet); every
child of crossover or mutation goes through repair, so it is always a valid path.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .aco import ant_walks, desirability, edge_weights, walk_limit
from .cost import CostGrid
from .paths import greedy_connect, remove_loops, repair


@dataclass
class GAParams:
    pop_size: int = 32
    max_generations: int = 60
    patience: int = 10  # stop after this many generations without improvement
    tournament: int = 3
    p_crossover: float = 0.8
    p_mutation: float = 0.6
    elite_k: int = 4  # elitism: the top K survive unchanged and are handed to ACO
    init_beta: float = 2.0  # heuristic bias of the initial walks
    mutation_span: int = 6  # longest segment (in steps) a mutation re-routes
    mutation_radius: int = 2  # how far the detour cell may lie from the segment


@dataclass
class GAResult:
    path: list[int] | None
    cost: float
    generations: int
    elites: list[tuple[float, list[int]]]  # (J, path), best first


def fitness(J: float) -> float:
    """GA fitness F = -J (Algorithm 2, step 4): higher is better."""
    return -J


def initial_population(cg: CostGrid, start: int, goal: int, n: int, rng, beta: float):
    """Randomised heuristic-biased walks; greedy best-first route if none arrives."""
    w = edge_weights(1.0, desirability(cg, goal), 1.0, beta)
    pop = [p for _, p in ant_walks(cg, start, goal, w, n, rng, walk_limit(cg, start, goal))]
    if not pop:
        g = greedy_connect(cg, start, goal)
        pop = [g] if g else []
    return pop


def crossover(p1: list[int], p2: list[int], rng) -> list[int]:
    """One-point crossover at a cell both parents visit: p1 up to it, p2 after it."""
    pos2 = {c: i for i, c in enumerate(p2)}
    shared = [i for i, c in enumerate(p1[1:-1], start=1) if c in pos2]
    if not shared:
        return list(p1)
    i = shared[int(rng.random() * len(shared))]
    return remove_loops(p1[:i] + p2[pos2[p1[i]]:])


def mutate(cg: CostGrid, path: list[int], rng, span: int, radius: int) -> list[int]:
    """Re-route a random segment through a random free detour cell near it."""
    if len(path) < 3:
        return list(path)
    g = cg.size
    r = rng.random(4)
    i = int(r[0] * (len(path) - 2))
    j = min(len(path) - 1, i + 2 + int(r[1] * (span - 1)))
    a, b = path[i], path[j]
    cx = (a // g + b // g) // 2 + int(r[2] * (2 * radius + 1)) - radius
    cy = (a % g + b % g) // 2 + int(r[3] * (2 * radius + 1)) - radius
    if not (0 <= cx < g and 0 <= cy < g) or cg.blocked[cx, cy]:
        return list(path)
    w = cx * g + cy
    child = repair(cg, path[: i + 1] + [w] + path[j:])
    return child if child is not None else list(path)


def tournament(costs: list[float], drawn) -> int:
    """Index of the fittest (highest F = -J) among the drawn individuals."""
    return int(max(drawn.tolist(), key=lambda i: fitness(costs[i])))


def ga(cg: CostGrid, start: int, goal: int, rng: np.random.Generator,
       params: GAParams | None = None, deadline: float | None = None) -> GAResult:
    """Evolve paths; returns the best and the elite K (for the ACO hand-over)."""
    P = params or GAParams()
    pop = initial_population(cg, start, goal, P.pop_size, rng, P.init_beta)
    scored = _unique([(cg.path_cost_flat(p), p) for p in pop])
    if not scored:
        return GAResult(None, np.inf, 0, [])
    gens, stale = 0, 0
    while gens < P.max_generations and stale < P.patience:
        if deadline is not None and time.perf_counter() > deadline:
            break
        costs = [c for c, _ in scored]
        n_child = P.pop_size - P.elite_k
        # all of this generation's draws at once (numpy calls are costly one by one)
        picks = rng.integers(len(scored), size=(n_child, 2, P.tournament))
        coins = rng.random((n_child, 2))
        children = []
        for c in range(n_child):
            if c % 8 == 7 and deadline is not None and time.perf_counter() > deadline:
                break
            p1 = scored[tournament(costs, picks[c, 0])][1]
            child = p1
            if coins[c, 0] < P.p_crossover:
                p2 = scored[tournament(costs, picks[c, 1])][1]
                child = crossover(p1, p2, rng)
            if coins[c, 1] < P.p_mutation:
                child = mutate(cg, child, rng, P.mutation_span, P.mutation_radius)
            children.append((cg.path_cost_flat(child), child))
        prev = scored[0][0]
        scored = _unique(scored[: P.elite_k] + children)[: P.pop_size]
        gens += 1
        stale = stale + 1 if scored[0][0] >= prev - 1e-12 else 0
    return GAResult(scored[0][1], scored[0][0], gens, scored[: P.elite_k])


def _unique(scored):
    """Sort by J and drop duplicate paths (keeps the population diverse)."""
    out, seen = [], set()
    for c, p in sorted(scored, key=lambda s: s[0]):
        t = tuple(p)
        if t not in seen:
            seen.add(t)
            out.append((c, p))
    return out

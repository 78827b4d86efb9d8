"""plan_route: the one entry point of the planner core (what the ROS service calls).

Never raises on bad input and never runs past its time budget: every problem comes
back as success=False with a message naming it.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from sim_world.core.grid_map import GridMap

from .aco import ACOParams, aco
from .astar import astar
from .cost import CostGrid, CostWeights, RouteCost, route_cost
from .ga import GAParams, ga
from .paths import greedy_connect, reachable
from .refine import refine

ALGORITHMS = ("GA", "ACO", "GA_ACO", "ASTAR")
MAX_BUDGET_S = 3600.0
# GA_ACO runs a lighter GA and ACO than either alone: each hands the other a good start
HYBRID_GA = GAParams(pop_size=12, max_generations=12, patience=3)
HYBRID_ACO = ACOParams(n_ants=16, max_iters=12, patience=3)


@dataclass
class PlanResult:
    success: bool
    message: str
    path: list[tuple[int, int]] = field(default_factory=list)
    cost: RouteCost | None = None
    iterations: int = 0  # GA generations + ACO iterations, or A* expansions
    time_s: float = 0.0
    proven_optimal: bool = False
    algorithm: str = ""


def _check_cell(name: str, cell, gm: GridMap) -> tuple[tuple[int, int] | None, str]:
    try:
        x, y = (int(c) for c in cell)
        if (x, y) != tuple(cell):
            raise ValueError
    except (TypeError, ValueError):
        return None, f"{name} must be an (x, y) pair of integers, got {cell!r}"
    g = gm.size
    if not (0 <= x < g and 0 <= y < g):
        return None, f"{name} {(x, y)} is off the {g}x{g} grid (0 <= x, y < {g})"
    if gm.obstacles[x, y]:
        return None, f"{name} {(x, y)} is inside an obstacle"
    if gm.restricted_mode == "hard" and gm.restricted[x, y]:
        return None, f"{name} {(x, y)} is inside a hard restricted zone"
    return (x, y), ""


def _validate(grid_map, start, goal, algorithm, weights, action_set, time_budget_s, seed):
    """The first problem with the request, or '' if there is none."""
    if algorithm not in ALGORITHMS:
        return f"unknown algorithm {algorithm!r}; allowed: {', '.join(ALGORITHMS)}"
    if action_set not in (4, 8):
        return f"action_set must be 4 or 8, got {action_set!r}"
    if not isinstance(weights, CostWeights):
        return f"weights must be a CostWeights, got {type(weights).__name__}"
    ok_budget = isinstance(time_budget_s, (int, float)) and not isinstance(time_budget_s, bool)
    if not ok_budget or not math.isfinite(time_budget_s) or not 0 < time_budget_s <= MAX_BUDGET_S:
        return f"time_budget_s must be a number in (0, {MAX_BUDGET_S:g}] seconds, got {time_budget_s!r}"
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        return f"seed must be an integer >= 0, got {seed!r}"
    if not isinstance(grid_map, GridMap):
        return f"grid_map must be a GridMap, got {type(grid_map).__name__}"
    return ""


def plan_route(grid_map: GridMap, start, goal, algorithm: str = "GA_ACO",
               weights: CostWeights | None = None, action_set: int = 8,
               time_budget_s: float = 1.0, seed: int = 0,
               ga_params: GAParams | None = None, aco_params: ACOParams | None = None) -> PlanResult:
    """Plan a route from start to goal minimising J of Eq. (7) with GA, ACO, GA_ACO
    (GA, then ACO seeded by the GA elites via Eq. (9), then local refinement) or ASTAR.

    When the budget runs out the best route found so far is returned."""
    t0 = time.perf_counter()
    weights = CostWeights() if weights is None else weights

    def fail(msg):
        return PlanResult(False, msg, time_s=time.perf_counter() - t0, algorithm=str(algorithm))

    try:
        msg = _validate(grid_map, start, goal, algorithm, weights, action_set, time_budget_s, seed)
        if msg:
            return fail(msg)
        s_cell, msg = _check_cell("start", start, grid_map)
        if msg:
            return fail(msg)
        g_cell, msg = _check_cell("goal", goal, grid_map)
        if msg:
            return fail(msg)
        deadline = t0 + float(time_budget_s)
        cg = CostGrid(grid_map, weights, action_set)
        s, g = cg.flat(s_cell), cg.flat(g_cell)
        if s == g:
            return _done(cg, grid_map, [s], algorithm, 0, t0, True, "start equals goal")
        if algorithm == "ASTAR":
            res = astar(cg, s, g, deadline)
            if res.path is not None:
                return _done(cg, grid_map, res.path, algorithm, res.expansions, t0, True, "optimal route")
            if res.complete:
                return fail(f"no route from start {s_cell} to goal {g_cell}")
            path = greedy_connect(cg, s, g)  # budget ran out: a valid if unproven route
            return _done(cg, grid_map, path, algorithm, res.expansions, t0, False,
                         "time budget ran out before A* finished; greedy route returned")
        if not reachable(cg, s, g):
            return fail(f"no route from start {s_cell} to goal {g_cell}")
        rng = np.random.default_rng(int(seed))
        iters, best = 0, None
        if algorithm in ("GA", "GA_ACO"):
            ga_deadline = deadline if algorithm == "GA" else t0 + 0.5 * float(time_budget_s)
            gp = ga_params or (HYBRID_GA if algorithm == "GA_ACO" else None)
            gres = ga(cg, s, g, rng, gp, ga_deadline)
            iters += gres.generations
            best = gres.path
        if algorithm in ("ACO", "GA_ACO"):
            seeds = gres.elites if algorithm == "GA_ACO" else None
            ap = aco_params or (HYBRID_ACO if algorithm == "GA_ACO" else None)
            ares = aco(cg, s, g, rng, ap, seeds, deadline)
            iters += ares.iterations
            if ares.path is not None:
                best = ares.path
        if best is None:  # budget gone before any search step: greedy first route
            best = greedy_connect(cg, s, g)
        if algorithm == "GA_ACO":
            best = refine(cg, best, deadline)
        timed_out = time.perf_counter() > deadline
        note = "time budget ran out; best route so far" if timed_out else "route found"
        return _done(cg, grid_map, best, algorithm, iters, t0, False, note)
    except Exception as exc:  # never let one request crash the service
        return fail(f"internal error: {type(exc).__name__}: {exc}")


def _done(cg, grid_map, path, algorithm, iters, t0, optimal, note):
    cells = [cg.cell(i) for i in path]
    rc = route_cost(cells, grid_map, cg.weights, cg.action_set)
    if not optimal:  # proven only if J meets the admissible lower bound
        lb = float(cg.lower_bound(cells[-1])[cg.flat(cells[0])])
        optimal = rc.J <= lb + 1e-9
    return PlanResult(True, note, cells, rc, iters, time.perf_counter() - t0, optimal, algorithm)

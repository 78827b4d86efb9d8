"""Route cost J of Eq. (7), its per-step form, and path validity.

Cells are (x, y) tuples; internally the planners use flat indices x * G + y.
A step "enters" its target cell: N_near and N_Z count entered cells, so the
start cell is never charged. Diagonal moves may pass between two diagonal
obstacles (only the entered cell matters), the same rule the world applies.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim_world.core.actions import energy_costs, moves
from sim_world.core.grid_map import GridMap


@dataclass(frozen=True)
class CostWeights:
    """The lambdas of Eq. (7). Defaults: a step costs 1, a near-obstacle step 0.5
    extra, a restricted step (penalty mode) 5 extra, energy 0.2 per unit."""

    lambda_l: float = 1.0  # per step of path length L
    lambda_o: float = 0.5  # per step into a cell 8-adjacent to an obstacle
    lambda_z: float = 5.0  # per step into a restricted cell (penalty mode)
    lambda_e: float = 0.2  # per energy unit (straight 1, diagonal sqrt 2)

    def __post_init__(self) -> None:
        for name in ("lambda_l", "lambda_o", "lambda_z", "lambda_e"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if self.lambda_l + self.lambda_e <= 0:
            raise ValueError("lambda_l + lambda_e must be > 0 (every step must cost something)")


@dataclass(frozen=True)
class RouteCost:
    """J of Eq. (7) with its four components."""

    J: float
    L: int
    N_near: int
    N_Z: int
    E: float


def near_obstacle_mask(obstacles: np.ndarray) -> np.ndarray:
    """(G, G) bool: free cells with an obstacle among their 8 neighbours."""
    obs = np.asarray(obstacles, dtype=bool)
    pad = np.pad(obs, 1)
    g = obs.shape[0]
    near = np.zeros_like(obs)
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            if dx or dy:
                near |= pad[1 + dx : 1 + dx + g, 1 + dy : 1 + dy + g]
    return near & ~obs


class CostGrid:
    """Eq. (7) per step, tabulated for one map: nbr[u, a] is the cell that move a
    enters from u (-1 if off-grid, obstacle or hard zone), step[u, a] its cost."""

    def __init__(self, grid_map: GridMap, weights: CostWeights, action_set: int) -> None:
        self.size = g = int(grid_map.size)
        self.weights = weights
        self.action_set = action_set
        self.moves = moves(action_set)
        self.energy = energy_costs(action_set)
        self.hard = grid_map.restricted_mode == "hard"
        self.obstacles = np.asarray(grid_map.obstacles, dtype=bool)
        self.restricted = np.asarray(grid_map.restricted, dtype=bool)
        self.blocked = self.obstacles | (self.restricted if self.hard else False)
        self.near = near_obstacle_mask(self.obstacles)
        zone_pen = self.restricted & ~self.hard
        enter = weights.lambda_l + weights.lambda_o * self.near + weights.lambda_z * zone_pen
        xs, ys = np.meshgrid(np.arange(g), np.arange(g), indexing="ij")
        tx = xs.reshape(-1, 1) + self.moves[:, 0]
        ty = ys.reshape(-1, 1) + self.moves[:, 1]
        inb = (tx >= 0) & (tx < g) & (ty >= 0) & (ty < g)
        tgt = np.where(inb, tx * g + ty, 0)
        ok = inb & ~self.blocked.reshape(-1)[tgt]
        self.nbr = np.where(ok, tgt, -1).astype(np.int64)
        self.step = np.where(ok, enter.reshape(-1)[tgt] + weights.lambda_e * self.energy, np.inf)
        self.move_index = {(int(dx), int(dy)): a for a, (dx, dy) in enumerate(self.moves)}
        self._lists = None

    def lists(self):
        """nbr and step as Python lists (fast scalar access for A*/GBFS)."""
        if self._lists is None:
            self._lists = (self.nbr.tolist(), self.step.tolist())
        return self._lists

    def flat(self, cell) -> int:
        return int(cell[0]) * self.size + int(cell[1])

    def cell(self, idx: int) -> tuple[int, int]:
        return (int(idx) // self.size, int(idx) % self.size)

    def min_step_costs(self) -> tuple[float, float]:
        """Cheapest straight and diagonal step (a step never costs less)."""
        w = self.weights
        return w.lambda_l + w.lambda_e, w.lambda_l + w.lambda_e * math.sqrt(2.0)

    def lower_bound(self, goal) -> np.ndarray:
        """(G*G,) admissible, consistent cost-to-goal bound: octile (A8) or Manhattan
        (A4) distance weighted by the cheapest straight/diagonal step."""
        g = self.size
        xs, ys = np.meshgrid(np.arange(g), np.arange(g), indexing="ij")
        dx = np.abs(xs - goal[0]).reshape(-1)
        dy = np.abs(ys - goal[1]).reshape(-1)
        cs, cd = self.min_step_costs()
        if self.action_set == 4:
            return cs * (dx + dy)
        lo, hi = np.minimum(dx, dy), np.maximum(dx, dy)
        return cs * (hi - lo) + min(cd, 2 * cs) * lo

    def path_cost_flat(self, path: list[int]) -> float:
        """Sum of step costs along a flat-index path (inf if any move is invalid)."""
        total = 0.0
        g = self.size
        _, step = self.lists()
        for u, v in zip(path, path[1:]):
            a = self.move_index.get((v // g - u // g, v % g - u % g))
            if a is None:
                return math.inf
            total += step[u][a]
        return total


def step_cost(u, v, grid_map: GridMap, weights: CostWeights, action_set: int) -> float:
    """Eq. (7) per step: lambda_l + lambda_o*[v near] + lambda_z*[v restricted] +
    lambda_e*energy(u->v). Summed over a path's steps it equals route_cost's J."""
    dx, dy = int(v[0]) - int(u[0]), int(v[1]) - int(u[1])
    mv = [tuple(m) for m in moves(action_set).tolist()]
    if (dx, dy) not in mv:
        raise ValueError(f"step {tuple(u)}->{tuple(v)} is not a move of A{action_set}")
    if not grid_map.in_bounds(v):
        raise ValueError(f"cell {tuple(v)} is off the {grid_map.size}x{grid_map.size} grid")
    x, y = int(v[0]), int(v[1])
    if grid_map.obstacles[x, y]:
        raise ValueError(f"cell {tuple(v)} is an obstacle")
    zone = bool(grid_map.restricted[x, y])
    if zone and grid_map.restricted_mode == "hard":
        raise ValueError(f"cell {tuple(v)} is in a hard restricted zone")
    near = bool(near_obstacle_mask(grid_map.obstacles)[x, y])
    energy = float(energy_costs(action_set)[mv.index((dx, dy))])
    return weights.lambda_l + weights.lambda_o * near + weights.lambda_z * zone + weights.lambda_e * energy


def route_cost(path, grid_map: GridMap, weights: CostWeights, action_set: int) -> RouteCost:
    """Eq. (7): J = lambda_l*L + lambda_o*N_near + lambda_z*N_Z + lambda_e*E.

    J is accumulated step by step in path order, so it equals the sum of step_cost
    exactly. Raises ValueError for a move that is not allowed (see validate_path).
    """
    cells = [(int(c[0]), int(c[1])) for c in path]
    if not cells:
        raise ValueError("path must contain at least one cell")
    if not grid_map.in_bounds(cells[0]):
        raise ValueError(f"cell {cells[0]} is off the {grid_map.size}x{grid_map.size} grid")
    near_mask = near_obstacle_mask(grid_map.obstacles)
    mv = [tuple(m) for m in moves(action_set).tolist()]
    en = energy_costs(action_set)
    J, n_near, n_z, energy = 0.0, 0, 0, 0.0
    for u, v in zip(cells, cells[1:]):
        d = (v[0] - u[0], v[1] - u[1])
        if d not in mv:
            raise ValueError(f"step {u}->{v} is not a move of A{action_set}")
        if not grid_map.in_bounds(v):
            raise ValueError(f"cell {v} is off the {grid_map.size}x{grid_map.size} grid")
        if grid_map.obstacles[v]:
            raise ValueError(f"cell {v} is an obstacle")
        zone = bool(grid_map.restricted[v])
        if zone and grid_map.restricted_mode == "hard":
            raise ValueError(f"cell {v} is in a hard restricted zone")
        near = bool(near_mask[v])
        e = float(en[mv.index(d)])
        n_near += near
        n_z += zone
        energy += e
        J += weights.lambda_l + weights.lambda_o * near + weights.lambda_z * zone + weights.lambda_e * e
    return RouteCost(J=J, L=len(cells) - 1, N_near=n_near, N_Z=n_z, E=energy)


def validate_path(path, grid_map: GridMap, start, goal, action_set: int) -> tuple[bool, str]:
    """(ok, reason): contiguous moves of the action set, in bounds, no obstacle, no
    hard zone, first cell == start, last cell == goal."""
    cells = [(int(c[0]), int(c[1])) for c in path]
    if not cells:
        return False, "path is empty"
    if cells[0] != tuple(start):
        return False, f"path starts at {cells[0]}, not at start {tuple(start)}"
    if cells[-1] != tuple(goal):
        return False, f"path ends at {cells[-1]}, not at goal {tuple(goal)}"
    for c in cells:
        if not grid_map.in_bounds(c):
            return False, f"cell {c} is off the grid"
        if grid_map.obstacles[c]:
            return False, f"cell {c} is an obstacle"
        if grid_map.restricted_mode == "hard" and grid_map.restricted[c]:
            return False, f"cell {c} is in a hard restricted zone"
    mv = {tuple(m) for m in moves(action_set).tolist()}
    for u, v in zip(cells, cells[1:]):
        if (v[0] - u[0], v[1] - u[1]) not in mv:
            return False, f"step {u}->{v} is not a move of A{action_set}"
    return True, "ok"

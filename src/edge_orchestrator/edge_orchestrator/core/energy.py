"""Energy-safe dispatch and flight (issue 29): Eq. (13)'s energy term counts the whole trip.

A trip is the flight to the task's goal and then on to the nearest recharge point:
    trip(x, g) = c(x -> g) + h(g),    h(y) = min over recharge points p of c(y -> p)
c is the least energy a path can drain (straight move 1, diagonal sqrt 2 units, as the world
drains them) over the cells a UAV may enter (obstacles, hard restricted cells excluded), so
no route, the planner's included, is cheaper. Energies are normalised by the UAV's capacity E_i.
  dispatch (Eq. 13):  b_i - (BOUND * trip(x_i, g_j) + SLACK) / E_i >= b_min   (b_min: the reserve)
  flight:             b_i - trip(x_i, g_j) / E_i < b_min -> the UAV hands its task back and
                      flies to recharge (uav_agent.core.agent_core)
BOUND and SLACK make of the least trip a bound never below the planner's route: GA_ACO's
routes (16 x 16 paper maps with goals spread, tuning seeds 1_000_000..1_000_019, 2,000 random
pairs) cost at most 1.41 x the least (a short one) and at most 0.41 units above 1.25 x the
least, so 1.25 x c + 1 covers each leg (tests/orchestrator/test_orch_energy.py checks other
maps); the gap between the two rules is what the policy may stray before it turns back.
The orchestrator and the agents build one EnergyRule from the same map, recharge points and
reserve (the runner from the EpisodeSpec, the nodes from /world/map). No rclpy.
"""
from __future__ import annotations

import collections
import math

import numpy as np

BOUND, SLACK = 1.25, 2.0   # x the least trip, + 1 unit per leg (module doc)
_FIELDS = 1024   # least-cost fields kept (one per goal cell; LRU)
_STEPS = ((0, 1, 1.0), (1, 0, 1.0), (0, -1, 1.0), (-1, 0, 1.0))
_DIAGONALS = ((1, 1), (1, -1), (-1, -1), (-1, 1))


def _moves(action_set: int) -> list:
    """(dx, dy, energy units) of the moves of an action set, as the world drains them."""
    return list(_STEPS) + ([(dx, dy, math.sqrt(2.0)) for dx, dy in _DIAGONALS] if action_set == 8 else [])


def least_cost(passable: np.ndarray, targets, action_set: int = 8) -> np.ndarray:
    """(G, G) float64: the least energy units from each cell to the nearest of `targets`
    (cells (k, 2)), entering only passable cells; inf where none can be reached."""
    g = passable.shape[0]
    cost = np.full((g, g), np.inf)
    for x, y in np.asarray(targets, dtype=np.int64).reshape(-1, 2):
        cost[x, y] = 0.0
    steps = _moves(action_set)
    while True:   # relax every move at once until nothing improves (at most the path length)
        best = cost.copy()
        for dx, dy, c in steps:   # from x a move to x + (dx, dy), which must be passable
            via = np.full((g, g), np.inf)
            src = (slice(max(-dx, 0), g - max(dx, 0)), slice(max(-dy, 0), g - max(dy, 0)))
            dst = (slice(max(dx, 0), g - max(-dx, 0)), slice(max(dy, 0), g - max(-dy, 0)))
            via[src] = np.where(passable[dst], cost[dst] + c, np.inf)
            np.minimum(best, via, out=best)
        if np.array_equal(best, cost):
            return cost
        cost = best


class EnergyRule:
    """The energy rule of one map: blocked (G, G) cells, recharge points, reserve b_min."""

    def __init__(self, blocked, points, reserve: float, action_set: int = 8):
        if not 0.0 <= float(reserve) < 1.0:
            raise ValueError(f"reserve: must be in [0, 1), got {reserve!r}")
        self.passable = ~np.asarray(blocked, dtype=bool)
        self.points = tuple((int(p[0]), int(p[1])) for p in points)
        if not self.points:
            raise ValueError("points: an energy rule needs at least one recharge point")
        self.reserve, self.action_set = float(reserve), int(action_set)
        self.home = least_cost(self.passable, self.points, self.action_set)   # h
        self._fields: collections.OrderedDict = collections.OrderedDict()

    def to(self, goal) -> np.ndarray:
        """(G, G) c(. -> goal), cached."""
        key = (int(goal[0]), int(goal[1]))
        f = self._fields.get(key)
        if f is None:
            f = self._fields[key] = least_cost(self.passable, [key], self.action_set)
            if len(self._fields) > _FIELDS:
                self._fields.popitem(last=False)
        else:
            self._fields.move_to_end(key)
        return f

    def trip(self, cell, goal) -> float:
        """trip(x, g) in energy units (inf: the goal or a recharge point cannot be reached)."""
        return float(self.to(goal)[int(cell[0]), int(cell[1])] + self.home[int(goal[0]), int(goal[1])])

    def dispatch_need(self, cells: np.ndarray, goals: np.ndarray, capacity: np.ndarray) -> np.ndarray:
        """(N, m) (BOUND * trip(x_i, g_j) + SLACK) / E_i: the normalised energy Eq. (13) sets aside."""
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        goals = np.asarray(goals, dtype=np.int64).reshape(-1, 2)
        trips = np.empty((len(cells), len(goals)))
        for j, g in enumerate(goals):
            trips[:, j] = self.to(g)[cells[:, 0], cells[:, 1]] + self.home[g[0], g[1]]
        return (BOUND * trips + SLACK) / np.asarray(capacity, dtype=np.float64)[:, None]

    def must_turn_back(self, cell, goal, energy: float, capacity: float) -> bool:
        """Flight: the UAV cannot finish the trip and keep its reserve (hand the task back)."""
        return float(energy) - self.trip(cell, goal) / float(capacity) < self.reserve

    def nearest_point(self, cell) -> tuple:
        """The recharge point least costly to reach from `cell` (ties: the first listed)."""
        costs = [self.to(p)[int(cell[0]), int(cell[1])] for p in self.points]
        return self.points[int(np.argmin(costs))]

    def way_home(self, cell, point, steps: int) -> tuple:
        """The cell `steps` moves along a least-cost path from `cell` to the recharge point
        `point` (the point itself when nearer): the waypoint a UAV flying home steers to, as
        it steers to a planner route's (Homing). Each move goes to the passable neighbour
        whose cost to the point plus the move's is least (the first of _STEPS, _DIAGONALS on
        ties), so the cells are a shortest path on the map the rule was built from."""
        field = self.to(point)
        here = (int(cell[0]), int(cell[1]))
        if not np.isfinite(field[here]):
            return (int(point[0]), int(point[1]))   # no path: steer straight at it
        moves = _moves(self.action_set)
        g = field.shape[0]
        for _ in range(int(steps)):
            if field[here] == 0.0:
                break
            best, step_to = field[here], None
            for dx, dy, c in moves:
                x, y = here[0] + dx, here[1] + dy
                if 0 <= x < g and 0 <= y < g and self.passable[x, y] and field[x, y] + c < best + 1e-9:
                    best, step_to = field[x, y] + c, (x, y)
            if step_to is None:
                break
            here = step_to
        return here

    def unreachable_points(self, start) -> list:
        """The recharge points no path from `start` reaches (a blocked one included)."""
        f = least_cost(self.passable, [start], self.action_set)
        return [p for p in self.points if not (self.passable[p] and np.isfinite(f[p]))]

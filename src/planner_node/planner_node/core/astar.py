"""A* on the per-step cost of Eq. (7): the exact-optimum reference planner."""
from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass

from .cost import CostGrid


@dataclass
class AStarResult:
    path: list[int] | None  # flat indices, None if no route (or budget ran out)
    cost: float  # J of the path (inf if none)
    expansions: int
    complete: bool  # False if the deadline stopped the search


def astar(cg: CostGrid, start: int, goal: int, deadline: float | None = None) -> AStarResult:
    """Optimal route under Eq. (7) step costs; heuristic CostGrid.lower_bound is
    consistent, so the first expansion of the goal is optimal."""
    nbr, step = cg.lists()
    h = cg.lower_bound(cg.cell(goal)).tolist()
    n = cg.size * cg.size
    best = [math.inf] * n
    parent = [-1] * n
    closed = bytearray(n)
    best[start] = 0.0
    heap = [(h[start], h[start], start)]
    expansions = 0
    while heap:
        _, _, u = heapq.heappop(heap)
        if closed[u]:
            continue
        if u == goal:
            path = [u]
            while path[-1] != start:
                path.append(parent[path[-1]])
            return AStarResult(path[::-1], best[goal], expansions, True)
        closed[u] = 1
        expansions += 1
        if deadline is not None and expansions % 256 == 0 and time.perf_counter() > deadline:
            return AStarResult(None, math.inf, expansions, False)
        gu = best[u]
        for v, c in zip(nbr[u], step[u]):
            if v < 0 or closed[v]:
                continue
            gv = gu + c
            if gv < best[v]:
                best[v] = gv
                parent[v] = u
                heapq.heappush(heap, (gv + h[v], h[v], v))
    return AStarResult(None, math.inf, expansions, True)

"""Local refinement of a finished route (the last step of GA_ACO)."""
from __future__ import annotations

import heapq
import math
import time

from .cost import CostGrid


def corridor(cg: CostGrid, path: list[int], radius: int = 1) -> bytearray:
    """Mask of the cells within Chebyshev distance radius of the path."""
    g = cg.size
    mask = bytearray(g * g)
    for c in path:
        x, y = divmod(c, g)
        for xx in range(max(0, x - radius), min(g, x + radius + 1)):
            base = xx * g
            for yy in range(max(0, y - radius), min(g, y + radius + 1)):
                mask[base + yy] = 1
    return mask


def best_in_corridor(cg: CostGrid, path: list[int], radius: int = 1):
    """Cheapest route from path[0] to path[-1] that stays within the corridor around
    the path: a local search whose neighbourhood is every route hugging this one."""
    nbr, step = cg.lists()
    mask = corridor(cg, path, radius)
    s, t = path[0], path[-1]
    best = {s: 0.0}
    parent = {s: -1}
    heap = [(0.0, s)]
    done = set()
    while heap:
        d, u = heapq.heappop(heap)
        if u in done:
            continue
        if u == t:
            out = [t]
            while out[-1] != s:
                out.append(parent[out[-1]])
            return d, out[::-1]
        done.add(u)
        for v, c in zip(nbr[u], step[u]):
            if v >= 0 and mask[v] and v not in done:
                nd = d + c
                if nd < best.get(v, math.inf):
                    best[v] = nd
                    parent[v] = u
                    heapq.heappush(heap, (nd, v))
    return math.inf, list(path)


def refine(cg: CostGrid, path: list[int], deadline: float | None = None,
           radius: int = 1, rounds: int = 4) -> list[int]:
    """Repeat the corridor search around the current route until it stops improving."""
    cost = cg.path_cost_flat(path)
    for _ in range(rounds):
        if deadline is not None and time.perf_counter() > deadline:
            break
        c, p = best_in_corridor(cg, path, radius)
        if c >= cost - 1e-12:
            break
        cost, path = c, p
    return path

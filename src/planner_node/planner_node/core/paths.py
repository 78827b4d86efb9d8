"""Path helpers shared by GA, ACO and the planner: loop removal, greedy reconnection,
reachability. All work on flat indices (x * G + y) of a CostGrid."""
from __future__ import annotations

import heapq
from collections import deque

from .cost import CostGrid


def remove_loops(path: list[int]) -> list[int]:
    """Cut every cycle: on revisiting a cell, drop everything since its first visit."""
    out: list[int] = []
    where: dict[int, int] = {}
    for c in path:
        k = where.get(c)
        if k is None:
            where[c] = len(out)
            out.append(c)
        else:
            for d in out[k + 1 :]:
                del where[d]
            del out[k + 1 :]
    return out


def octile(cg: CostGrid, a: int, b: int) -> float:
    """Move-count distance between two cells (octile for A8, Manhattan for A4)."""
    g = cg.size
    dx, dy = abs(a // g - b // g), abs(a % g - b % g)
    if cg.action_set == 4:
        return float(dx + dy)
    return max(dx, dy) + 0.41421356 * min(dx, dy)


def greedy_connect(cg: CostGrid, a: int, b: int, max_expand: int | None = None) -> list[int] | None:
    """Greedy best-first search from a to b ordered by octile distance to b only
    (no path cost): a complete, cheap way to reconnect or to get a first route."""
    if a == b:
        return [a]
    nbr, _ = cg.lists()
    parent = {a: -1}
    heap = [(octile(cg, a, b), a)]
    limit = max_expand if max_expand is not None else cg.size * cg.size
    expanded = 0
    while heap and expanded < limit:
        _, u = heapq.heappop(heap)
        expanded += 1
        for v in nbr[u]:
            if v < 0 or v in parent:
                continue
            parent[v] = u
            if v == b:
                path = [v]
                while path[-1] != a:
                    path.append(parent[path[-1]])
                return path[::-1]
            heapq.heappush(heap, (octile(cg, v, b), v))
    return None


def reachable(cg: CostGrid, a: int, b: int) -> bool:
    """Breadth-first flood fill: is there any route from a to b?"""
    if a == b:
        return True
    nbr, _ = cg.lists()
    seen = bytearray(cg.size * cg.size)
    seen[a] = 1
    q = deque([a])
    while q:
        u = q.popleft()
        for v in nbr[u]:
            if v >= 0 and not seen[v]:
                if v == b:
                    return True
                seen[v] = 1
                q.append(v)
    return False


def repair(cg: CostGrid, path: list[int]) -> list[int] | None:
    """Make a path valid: reconnect non-adjacent consecutive cells greedily, then
    remove loops. None if a gap cannot be bridged."""
    if not path:
        return None
    g = cg.size
    out = [path[0]]
    for v in path[1:]:
        u = out[-1]
        if u == v:
            continue
        if (v // g - u // g, v % g - u % g) in cg.move_index:
            out.append(v)
            continue
        seg = greedy_connect(cg, u, v)
        if seg is None:
            return None
        out.extend(seg[1:])
    return remove_loops(out)

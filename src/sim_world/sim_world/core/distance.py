"""Geodesic (BFS hop-count) distance fields on the static map, by numpy wavefront relaxation.

The distance of a cell is the least number of moves of the action set (A4 or A8, each move
one hop, no corner-cutting rule: only the entered cell matters, as in the world) from that
cell to the target, never entering a blocked cell (obstacle, or hard restricted cell).
Unreachable cells hold UNREACHABLE. Both action sets are symmetric, so distance from the
target equals distance to it.
"""
from __future__ import annotations

import numpy as np

from .actions import moves

UNREACHABLE = np.int32(1 << 20)  # larger than any path, small enough that +1 never overflows


def distance_fields(passable: np.ndarray, targets: np.ndarray, action_set: int = 8) -> np.ndarray:
    """(M, G, G) int32 BFS distances to targets[m] over passable[m] ((M, G, G) bool).

    targets: (M, 2) int cells. The target cell itself is distance 0 even if blocked.
    Relaxation runs all M fields at once and stops when no field changes.
    """
    passable = np.asarray(passable, dtype=bool)
    if passable.ndim == 2:
        passable = passable[None]
    targets = np.asarray(targets, dtype=np.int64).reshape(-1, 2)
    m, g, _ = passable.shape
    if targets.shape[0] != m:
        raise ValueError(f"targets: need {m} cells, got {targets.shape[0]}")
    if ((targets < 0) | (targets >= g)).any():
        raise ValueError(f"targets: cells must lie in [0, {g - 1}]^2")
    # padded so every shift reads a border of UNREACHABLE
    d = np.full((m, g + 2, g + 2), UNREACHABLE, dtype=np.int32)
    rows = np.arange(m)
    d[rows, targets[:, 0] + 1, targets[:, 1] + 1] = 0
    open_ = np.zeros((m, g + 2, g + 2), dtype=bool)
    open_[:, 1:-1, 1:-1] = passable
    open_[rows, targets[:, 0] + 1, targets[:, 1] + 1] = True
    inner = d[:, 1:-1, 1:-1]
    deltas = moves(action_set)
    best = np.empty((m, g, g), dtype=np.int32)
    for _ in range(g * g):
        np.copyto(best, inner)
        for dx, dy in deltas:
            nb = d[:, 1 + dx:g + 1 + dx, 1 + dy:g + 1 + dy]
            np.minimum(best, nb + 1, out=best)
        best[~open_[:, 1:-1, 1:-1]] = UNREACHABLE
        if np.array_equal(best, inner):
            break
        inner[...] = best
    return inner.copy()


def distance_field(passable: np.ndarray, target, action_set: int = 8) -> np.ndarray:
    """(G, G) int32 BFS distance to one target cell (see distance_fields)."""
    return distance_fields(np.asarray(passable)[None], np.asarray(target)[None], action_set)[0]

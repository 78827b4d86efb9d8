"""Geodesic (BFS hop-count) distance fields on the static map, by bitboard flood fill.

The distance of a cell is the least number of moves of the action set (A4 or A8, each move
one hop, no corner-cutting rule: only the entered cell matters, as in the world) from that
cell to the target, never entering a blocked cell (obstacle, or hard restricted cell).
Unreachable cells hold UNREACHABLE. Both action sets are symmetric, so distance from the
target equals distance to it.
"""
from __future__ import annotations

import numpy as np

UNREACHABLE = np.int32(1 << 20)  # larger than any path, small enough that +1 never overflows


def distance_fields(passable: np.ndarray, targets: np.ndarray, action_set: int = 8) -> np.ndarray:
    """(M, G, G) int32 BFS distances to targets[m] over passable[m] ((M, G, G) bool).

    targets: (M, 2) int cells. The target cell itself is distance 0 even if blocked.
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
    out = np.empty((m, g, g), dtype=np.int32)
    for k in range(m):
        out[k] = distance_field(passable[k], targets[k], action_set)
    return out


def distance_field(passable: np.ndarray, target, action_set: int = 8) -> np.ndarray:
    """(G, G) int32 BFS distance to one target cell (see distance_fields; same values).

    BFS layers as bitboards (see reachable): d(cell) = how many layers miss the cell.
    """
    layers, g, w = _flood_layers(passable, target, action_set)
    nbytes = (g * w + 7) // 8
    raw = b"".join(r.to_bytes(nbytes, "little") for r in layers)
    bits = np.unpackbits(np.frombuffer(raw, dtype=np.uint8).reshape(len(layers), nbytes),
                         axis=1, bitorder="little", count=g * w)
    inside = bits.reshape(len(layers), g, w)[:, :, :g]
    d = len(layers) - inside.sum(axis=0, dtype=np.int32)
    d[~inside[-1].astype(bool)] = UNREACHABLE
    return d


def _flood_layers(passable, target, action_set: int):
    """BFS layers from target as bitboards: [cells within 0 moves, within 1, ...] (last: all)."""
    passable = np.asarray(passable, dtype=bool)
    g = passable.shape[0]
    tx, ty = int(target[0]), int(target[1])
    if passable.shape != (g, g):
        raise ValueError(f"passable: must be a square (G, G) array, got {passable.shape}")
    if not (0 <= tx < g and 0 <= ty < g):
        raise ValueError(f"targets: cells must lie in [0, {g - 1}]^2")
    if action_set not in (4, 8):
        raise ValueError(f"action_set: must be 4 or 8, got {action_set!r}")
    w = g + 1  # the spare column is always closed, so no shift wraps between rows
    padded = np.zeros((g, w), dtype=bool)
    padded[:, :g] = passable
    free = int.from_bytes(np.packbits(padded.reshape(-1), bitorder="little").tobytes(), "little")
    r = 1 << (tx * w + ty)
    free |= r  # the target itself counts even if blocked, as in distance_fields
    layers = [r]
    while True:
        if action_set == 8:
            h = r | (r << 1) | (r >> 1)
            n = (h | (h << w) | (h >> w)) & free
        else:
            n = (r | (r << 1) | (r >> 1) | (r << w) | (r >> w)) & free
        if n == r:
            return layers, g, w
        r = n
        layers.append(r)


def reachable(passable: np.ndarray, target, action_set: int = 8) -> np.ndarray:
    """(G, G) bool: cells with a path to `target` (exactly distance_field(...) < UNREACHABLE).

    A bitboard flood fill on one Python int: a few dozen integer ops instead of a wavefront.
    """
    layers, g, w = _flood_layers(passable, target, action_set)
    bits = np.unpackbits(np.frombuffer(layers[-1].to_bytes((g * w + 7) // 8, "little"), dtype=np.uint8),
                         bitorder="little", count=g * w)
    return bits.reshape(g, w)[:, :g].astype(bool)

"""Observation mode `bfs_oracle`: o_t plus the whole-map BFS progress, an oracle no UAV has.

o_t = [x_t, y_t, x_g, y_g, dx, dy, local obstacle indicators, E_t, reliability/context], made
exact here as a float32 vector of OBS_DIM = 32, each entry in [-1, 1]:

  0 x      x / (G-1)                      UAV cell
  1 y      y / (G-1)
  2 gx     gx / (G-1)                     local goal: the UAV's target cell (task goal or
  3 gy     gy / (G-1)                     the planner's next waypoint)
  4 dx     (gx - x) / (G-1)               goal minus position
  5 dy     (gy - y) / (G-1)
  6-13  blocked_<dir>  1 if the A8 neighbour is an obstacle, off the grid or hard restricted
  14-21 uav_<dir>      1 if another UAV in the air (alive, enabled, not arrived) is there
  22 energy  E_t, remaining energy normalized by the UAV's capacity, 0..1
  23 rep     reliability 0..1 (1.0 when unknown)
  24-31 progress_<dir>  clip(d(cell) - d(neighbour), -1, 1), d the BFS geodesic distance to
        the local goal on the static map (distance.py, the world's action set); -1 when the
        neighbour is blocked. It is the edge's bounded map context: +1 = a step closer.

<dir> runs over A8 in actions.MOVE_NAMES order (N, E, S, W, NE, SE, SW, NW). A4 policies get
the same vector (only their action head has 4 outputs).
"""
from __future__ import annotations

import numpy as np

from ..actions import MOVE_NAMES, MOVES
from ..distance import UNREACHABLE

OBS_DIM = 32
_SLICES = {"blocked": slice(6, 14), "uav": slice(14, 22), "progress": slice(24, 32)}


def obs_fields() -> list[str]:
    """Names of the OBS_DIM entries, in order."""
    names = ["x", "y", "gx", "gy", "dx", "dy"]
    names += [f"blocked_{m}" for m in MOVE_NAMES]
    names += [f"uav_{m}" for m in MOVE_NAMES]
    names += ["energy", "rep"]
    names += [f"progress_{m}" for m in MOVE_NAMES]
    assert len(names) == OBS_DIM
    return names


def build_observations(world, distance_fields=None, rep=None) -> np.ndarray:
    """Observation o_t of Section 5.2 for every UAV of a BatchWorld: (B, N, OBS_DIM) float32.

    world: a BatchWorld (reads positions, targets, energy, alive/enabled/arrived, blocked).
    distance_fields: (B, N, G, G) BFS distances to each UAV's target (world.distance_fields()
    when None). rep: (B, N) reliability in [0, 1], or None for 1.0.
    """
    B, N, G = world.B, world.N, world.G
    if distance_fields is None:
        distance_fields = world.distance_fields()
    pos = world.positions.astype(np.int64)
    goal = world.targets.astype(np.int64)
    scale = 1.0 / (G - 1)  # double, as in observe_one, so both round alike
    out = np.empty((B, N, OBS_DIM), dtype=np.float32)
    out[..., 0:2] = pos * scale
    out[..., 2:4] = goal * scale
    out[..., 4:6] = (goal - pos) * scale
    nx = pos[..., 0:1] + 1 + MOVES[:, 0]  # (B, N, 8) padded neighbour coordinates
    ny = pos[..., 1:2] + 1 + MOVES[:, 1]
    bidx = np.arange(B)[:, None, None]
    pad_blocked = np.ones((B, G + 2, G + 2), dtype=bool)
    pad_blocked[:, 1:-1, 1:-1] = world.blocked
    nb_blocked = pad_blocked[bidx, nx, ny]
    out[..., _SLICES["blocked"]] = nb_blocked
    present = world.alive & world.enabled & ~world.arrived
    diff = pos[:, None, :, :] - pos[:, :, None, :]  # [b, i, j] = pos_j - pos_i
    other = present[:, None, :] & ~np.eye(N, dtype=bool)[None]
    hit = (diff[:, :, :, None, :] == MOVES[None, None, None, :, :]).all(-1) & other[..., None]
    out[..., _SLICES["uav"]] = hit.any(axis=2)
    out[..., 22] = world.energy
    out[..., 23] = 1.0 if rep is None else np.asarray(rep, dtype=np.float32)
    d = np.full((B, N, G + 2, G + 2), UNREACHABLE, dtype=np.int64)
    d[:, :, 1:-1, 1:-1] = distance_fields
    nidx = np.arange(N)[None, :, None]
    here = d[bidx, nidx, pos[..., 0:1] + 1, pos[..., 1:2] + 1]
    prog = np.clip(here - d[bidx, nidx, nx, ny], -1, 1).astype(np.float32)
    prog[nb_blocked] = -1.0
    out[..., _SLICES["progress"]] = prog
    return out


def observe_one(blocked: np.ndarray, pos, goal, energy: float, rep: float | None,
                others, distance_field: np.ndarray) -> np.ndarray:
    """Observation o_t of Section 5.2 for one UAV: (OBS_DIM,) float32, equal to its row of
    build_observations.

    blocked: (G, G) bool (obstacles and hard restricted cells, e.g. GridMap.blocked());
    pos, goal: cells; others: cells of the other UAVs in the air; distance_field: (G, G)
    BFS distances to goal.
    """
    g = blocked.shape[0]
    x, y = int(pos[0]), int(pos[1])
    gx, gy = int(goal[0]), int(goal[1])
    s = 1.0 / (g - 1)
    o = [x * s, y * s, gx * s, gy * s, (gx - x) * s, (gy - y) * s]
    occupied = {(int(c[0]), int(c[1])) for c in others}
    nb_blocked, nb_uav, prog = [], [], []
    here = int(distance_field[x, y])
    for dx, dy in MOVES.tolist():
        cx, cy = x + dx, y + dy
        inside = 0 <= cx < g and 0 <= cy < g
        is_blocked = not inside or bool(blocked[cx, cy])
        nb_blocked.append(float(is_blocked))
        nb_uav.append(float((cx, cy) in occupied))
        if is_blocked:
            prog.append(-1.0)
        else:
            prog.append(float(max(-1, min(1, here - int(distance_field[cx, cy])))))
    o += nb_blocked + nb_uav + [energy, 1.0 if rep is None else rep] + prog
    return np.asarray(o, dtype=np.float32)

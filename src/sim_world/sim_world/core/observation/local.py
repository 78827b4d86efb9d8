"""Observation mode `local`: the paper's o_t (Section 5.2) made exact, nothing beyond a window.

o_t = [x_t, y_t, x_g, y_g, dx, dy, local obstacle indicators, E_t, reliability] as a float32
vector of local_obs_dim(R) = 9 + 3 (2R+1)^2 entries, each in [-1, 1] (W = 2R + 1):

  0 x, 1 y       cell / (G-1)
  2 gx, 3 gy     local goal (task goal or the planner's waypoint) / (G-1)
  4 dx, 5 dy     (goal - cell) / (G-1)
  6 energy       E_t, remaining energy / capacity
  7 rep          reliability (1.0 when unknown)
  8 cell         1 / (G-1): one cell in the units of entries 0-5 (turns dx, dy into cells)
  9 + c W^2 + k  the egocentric window, channel-major (C, W, W): k = i * W + j for the cell at
                 offset (i - R, j - R) from the UAV (i over x, j over y); channel c = 0 blocked
                 (obstacle, off the grid or hard restricted), 1 penalty restricted, 2 another
                 UAV in the air (alive, enabled, not arrived) there. Own cell: k = R * W + R.

No entry is computed from the map beyond the window (no distance field): the policy must
find its own way, and the planner's waypoints are what tell it about the rest of the map.
`LocalObserver` is the vectorized (B, N) path, `observe_local_one` the one-UAV path of the
agent node; they agree exactly (tests/sim_world/test_observation_modes.py).
"""
from __future__ import annotations

import numpy as np

from ..batch import HARD, OBSTACLE, PENALTY

DEFAULT_RADIUS = 3
MAX_RADIUS = 32
N_SCALARS = 9
CHANNELS = ("blocked", "penalty", "uav")
_BLOCK, _PEN, _UAV = 1, 2, 4  # channel bits of the padded code grid


def check_radius(radius) -> int:
    if isinstance(radius, bool) or not isinstance(radius, (int, np.integer)) or not 1 <= radius <= MAX_RADIUS:
        raise ValueError(f"radius: window radius R must be an integer in [1, {MAX_RADIUS}], got {radius!r}")
    return int(radius)


def local_obs_dim(radius: int = DEFAULT_RADIUS) -> int:
    w = 2 * check_radius(radius) + 1
    return N_SCALARS + len(CHANNELS) * w * w


def local_fields(radius: int = DEFAULT_RADIUS) -> list[str]:
    """Names of the local_obs_dim(radius) entries, in order ("blocked_-1_2": offset (-1, 2))."""
    r = check_radius(radius)
    names = ["x", "y", "gx", "gy", "dx", "dy", "energy", "rep", "cell"]
    names += [f"{c}_{i}_{j}" for c in CHANNELS for i in range(-r, r + 1) for j in range(-r, r + 1)]
    return names


def _scalars(out, pos, goal, energy, rep, g: int) -> None:
    scale = 1.0 / (g - 1)  # a double, as in observe_local_one, so both paths round alike
    out[..., 0:2] = pos * scale
    out[..., 2:4] = goal * scale
    out[..., 4:6] = (goal - pos) * scale
    out[..., 6] = energy
    out[..., 7] = rep
    out[..., 8] = scale


class LocalObserver:
    """The `local` o_t for every UAV of a BatchWorld, (B, N, local_obs_dim(R)) float32.

    Keeps the maps as one padded code grid (B, G+2R, G+2R) (re-read only for envs whose
    world.map_epoch moved), gathers every window with one precomputed offset table into a
    reused buffer, and writes each channel with one bit test: numpy passes over the output
    are what this costs, so there are as few as the layout allows.
    """

    def __init__(self, radius: int = DEFAULT_RADIUS):
        self.radius = check_radius(radius)
        self.width = 2 * self.radius + 1
        self.obs_dim = local_obs_dim(self.radius)
        self._shape = None

    def _bind(self, world) -> None:
        r, w, g = self.radius, self.width, world.G
        q = g + 2 * r
        self._shape, self._q = (world.B, world.N, g), q
        self._grid = np.full(world.B * q * q, _BLOCK, dtype=np.uint8)  # off-grid everywhere first
        self._epoch = np.full(world.B, -1, dtype=np.int64)
        k = np.arange(w)
        self._offsets = (k[:, None] * q + k[None, :]).reshape(-1).astype(np.intp)
        self._bbase = (np.arange(world.B, dtype=np.intp) * q * q)[:, None]
        self._center = r * w + r
        self._others = ~np.eye(world.N, dtype=bool)[None]
        self._idx = np.empty((world.B, world.N, w * w), dtype=np.intp)
        self._codes = np.empty((world.B, world.N, w * w), dtype=np.uint8)
        self._chan = np.empty((world.B, world.N, len(CHANNELS), w * w), dtype=np.uint8)

    def _refresh(self, world) -> None:
        stale = np.flatnonzero(world.map_epoch != self._epoch)
        if stale.size:
            r, g, q = self.radius, world.G, self._q
            flags = world.cell_flags(stale)
            code = np.where(flags & (OBSTACLE | HARD), _BLOCK, 0) | np.where(flags & PENALTY, _PEN, 0)
            self._grid.reshape(world.B, q, q)[stale, r:r + g, r:r + g] = code
            self._epoch[stale] = world.map_epoch[stale]

    def __call__(self, world, rep=None, out: np.ndarray | None = None) -> np.ndarray:
        if self._shape != (world.B, world.N, world.G):
            self._bind(world)
        self._refresh(world)
        B, N, g, q, ww = world.B, world.N, world.G, self._q, self.width ** 2
        pos = world.positions.astype(np.intp)
        if out is None:
            out = np.empty((B, N, self.obs_dim), dtype=np.float32)
        _scalars(out, pos, world.targets, world.energy, 1.0 if rep is None else rep, g)
        corner = self._bbase + pos[..., 0] * q + pos[..., 1]  # window (0, 0) = cell - (R, R)
        grid, codes = self._grid, self._codes
        np.add(corner[..., None], self._offsets, out=self._idx)
        present = world.alive & world.enabled & ~world.arrived if N > 1 else None
        if present is not None:
            mine = (corner + (self.radius * q + self.radius))[present]
            grid[mine] |= _UAV
        np.take(grid, self._idx, out=codes)
        if present is not None:
            grid[mine] &= _BLOCK | _PEN
        chan = self._chan  # channel-major bytes first: then one uint8 -> float32 pass
        np.bitwise_and(codes, _BLOCK, out=chan[:, :, 0])
        np.right_shift(codes, 1, out=chan[:, :, 1])
        np.bitwise_and(chan[:, :, 1], 1, out=chan[:, :, 1])
        np.right_shift(codes, 2, out=chan[:, :, 2])
        if present is not None:  # the own cell: only another UAV in the air there counts
            same = (corner[:, :, None] == corner[:, None, :]) & present[:, None, :] & self._others
            chan[:, :, 2, self._center] = same.any(axis=2)
        out[..., N_SCALARS:] = chan.reshape(B, N, -1)
        return out


def observe_local_one(blocked: np.ndarray, penalty: np.ndarray | None, pos, goal, energy: float,
                      rep: float | None, others, radius: int = DEFAULT_RADIUS) -> np.ndarray:
    """The `local` o_t of one UAV, (local_obs_dim(R),) float32: its row of LocalObserver.

    blocked: (G, G) bool (obstacles and hard restricted cells, GridMap.blocked());
    penalty: (G, G) bool penalty restricted cells (GridMap.penalty()) or None; pos, goal:
    cells; others: cells of the other UAVs in the air.
    """
    r = check_radius(radius)
    g, w = blocked.shape[0], 2 * r + 1
    x, y = int(pos[0]), int(pos[1])
    pad_b = np.ones((g + 2 * r, g + 2 * r), dtype=bool)
    pad_b[r:r + g, r:r + g] = blocked
    pad_p = np.zeros_like(pad_b)
    if penalty is not None:
        pad_p[r:r + g, r:r + g] = penalty
    uav = np.zeros((w, w), dtype=bool)
    for c in others:
        i, j = int(c[0]) - x + r, int(c[1]) - y + r
        if 0 <= i < w and 0 <= j < w:
            uav[i, j] = True
    window = np.stack([pad_b[x:x + w, y:y + w], pad_p[x:x + w, y:y + w], uav])  # (C, W, W)
    out = np.empty(local_obs_dim(r), dtype=np.float32)
    _scalars(out, np.array([x, y]), np.array([int(goal[0]), int(goal[1])]), energy,
             1.0 if rep is None else rep, g)
    out[N_SCALARS:] = window.reshape(-1)
    return out

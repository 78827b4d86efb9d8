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
from numpy.lib.stride_tricks import sliding_window_view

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


def _scalars(pos, goal, energy, rep, g: int) -> np.ndarray:
    """(K, N_SCALARS) float32 entries 0-8 of K UAVs (pos, goal (K, 2) ints; energy, rep (K,)
    or scalars): built contiguous, then copied into o_t once. Products are taken in float64
    and rounded once to float32, in both paths."""
    scale = 1.0 / (g - 1)
    sc = np.empty((len(pos), N_SCALARS), dtype=np.float32)
    np.multiply(pos, scale, out=sc[:, 0:2])
    np.multiply(goal, scale, out=sc[:, 2:4])
    np.multiply(np.subtract(goal, pos), scale, out=sc[:, 4:6])
    sc[:, 6] = energy
    sc[:, 7] = rep
    sc[:, 8] = scale
    return sc


class LocalObserver:
    """The `local` o_t for every UAV of a BatchWorld, (B, N, local_obs_dim(R)) float32.

    Numpy passes over the output are what this costs, so each step makes as few as it can:
    the windows land as channel-major bytes in one reused buffer, then one uint8 -> float32
    copy. Two ways to get the bytes, the same result:
    - tables (while B + 64 map tables fit table_bytes): per distinct map (keyed by its cell
      flags), every cell's static window rows; a step is one row gather plus the few UAV
      pairs that see each other. Up to max_tables are kept (the maps no env flies go first
      when full), so a trainer's pool of maps is built once, not at every reset;
    - gather (otherwise): one padded code grid (B, G+2R, G+2R) and an offset gather per cell.
    Envs are re-read only when world.map_epoch moved.
    """

    def __init__(self, radius: int = DEFAULT_RADIUS, table_bytes: int = 256 * 2**20, max_tables: int = 2048):
        self.radius = check_radius(radius)
        self.width = 2 * self.radius + 1
        self.obs_dim = local_obs_dim(self.radius)
        self.table_bytes, self.max_tables = int(table_bytes), int(max_tables)
        self._shape = None

    def _bind(self, world) -> None:
        r, w, g, B, N = self.radius, self.width, world.G, world.B, world.N
        q, ww = g + 2 * r, w * w
        self._shape, self._q = (B, N, g), q
        self._epoch = np.full(B, -1, dtype=np.int64)
        self._center = r * w + r
        self._others = ~np.eye(N, dtype=bool)[None]
        self._chan = np.empty((B, N, len(CHANNELS), ww), dtype=np.uint8)
        per_map = g * g * len(CHANNELS) * ww
        self.use_tables = (B + 64) * per_map <= self.table_bytes
        self._cap = max(B + 64, min(self.max_tables, self.table_bytes // per_map))
        if self.use_tables:
            self._tables = np.empty((self._cap * g * g, len(CHANNELS) * ww), dtype=np.uint8)
            self._slot = np.zeros(B, dtype=np.intp)
            self._slots, self._keys = {}, []
            bi = np.arange(B, dtype=np.int64)[:, None, None] * N + np.arange(N)[None, :, None]
            self._pair_base = (bi * len(CHANNELS) + 2) * ww  # flat start of [b, i]'s uav channel
        else:
            self._grid = np.full(B * q * q, _BLOCK, dtype=np.uint8)  # off-grid everywhere first
            k = np.arange(w)
            self._offsets = (k[:, None] * q + k[None, :]).reshape(-1).astype(np.intp)
            self._bbase = (np.arange(B, dtype=np.intp) * q * q)[:, None]
            self._idx = np.empty((B, N, ww), dtype=np.intp)
            self._codes = np.empty((B, N, ww), dtype=np.uint8)

    def _codes_of(self, flags: np.ndarray) -> np.ndarray:
        """(K, G+2R, G+2R) uint8 padded channel bits of (K, G, G) cell flags."""
        r, g = self.radius, flags.shape[-1]
        pad = np.full((len(flags), g + 2 * r, g + 2 * r), _BLOCK, dtype=np.uint8)
        pad[:, r:r + g, r:r + g] = (np.where(flags & (OBSTACLE | HARD), _BLOCK, 0)
                                    | np.where(flags & PENALTY, _PEN, 0))
        return pad

    def _refresh(self, world) -> None:
        stale = np.flatnonzero(world.map_epoch != self._epoch)
        if not stale.size:
            return
        if not self.use_tables:
            self._grid.reshape(world.B, self._q, self._q)[stale] = self._codes_of(world.cell_flags(stale))
        else:
            for b, flags in zip(stale.tolist(), world.cell_flags(stale)):
                key = flags.tobytes()
                if key not in self._slots:
                    self._slots[key] = self._add_table(flags)
                self._slot[b] = self._slots[key]
        self._epoch[stale] = world.map_epoch[stale]

    def _add_table(self, flags: np.ndarray) -> int:
        """Store one map's window rows: row x * G + y holds the (C, W, W) bytes of cell (x, y)."""
        if len(self._keys) == self._cap:  # keep only the maps some env still flies
            used = np.unique(self._slot)
            gg = flags.size
            self._tables[:len(used) * gg] = self._tables.reshape(self._cap, gg, -1)[used].reshape(len(used) * gg, -1)
            self._keys = [self._keys[u] for u in used.tolist()]
            self._slots = {k: i for i, k in enumerate(self._keys)}
            self._slot[:] = np.searchsorted(used, self._slot)
        slot, g, w = len(self._keys), flags.shape[0], self.width
        pad = self._codes_of(flags[None])[0]
        win = sliding_window_view(pad, (w, w))  # (G, G, W, W)
        rows = self._tables[slot * g * g:(slot + 1) * g * g].reshape(g, g, len(CHANNELS), w * w)
        rows[:, :, 0] = (win & _BLOCK).reshape(g, g, -1)
        rows[:, :, 1] = (win >> 1).reshape(g, g, -1)
        rows[:, :, 2] = 0
        self._keys.append(flags.tobytes())
        return slot

    def _windows_from_tables(self, world, pos, present) -> None:
        g, r, w, chan = world.G, self.radius, self.width, self._chan
        rows = self._slot[:, None] * (g * g) + pos[..., 0] * g + pos[..., 1]
        # every index is in range by construction; mode="clip" skips numpy's buffered bounds check
        np.take(self._tables, rows, axis=0, out=chan.reshape(world.B, world.N, -1), mode="clip")
        if present is not None:  # other UAVs in the air within R of each UAV
            x, y = pos[..., 0].astype(np.int32), pos[..., 1].astype(np.int32)
            dx = x[:, None, :] - x[:, :, None]  # [b, i, j] = x_j - x_i
            dy = y[:, None, :] - y[:, :, None]
            sees = (np.abs(dx) <= r) & (np.abs(dy) <= r) & present[:, None, :] & self._others
            k = self._pair_base + (dx + r) * w + (dy + r)
            chan.reshape(-1)[k[sees]] = 1

    def _windows_from_grid(self, world, pos, present) -> None:
        q, r, grid, codes, chan = self._q, self.radius, self._grid, self._codes, self._chan
        corner = self._bbase + pos[..., 0] * q + pos[..., 1]  # window (0, 0) = cell - (R, R)
        np.add(corner[..., None], self._offsets, out=self._idx)
        if present is not None:
            mine = (corner + (r * q + r))[present]
            grid[mine] |= _UAV
        np.take(grid, self._idx, out=codes, mode="clip")
        if present is not None:
            grid[mine] &= _BLOCK | _PEN
        np.bitwise_and(codes, _BLOCK, out=chan[:, :, 0])
        np.right_shift(codes, 1, out=chan[:, :, 1])
        np.bitwise_and(chan[:, :, 1], 1, out=chan[:, :, 1])
        np.right_shift(codes, 2, out=chan[:, :, 2])
        if present is not None:  # the own cell: only another UAV in the air there counts
            same = (corner[:, :, None] == corner[:, None, :]) & present[:, None, :] & self._others
            chan[:, :, 2, self._center] = same.any(axis=2)

    def __call__(self, world, rep=None, out: np.ndarray | None = None) -> np.ndarray:
        if self._shape != (world.B, world.N, world.G):
            self._bind(world)
        self._refresh(world)
        B, N = world.B, world.N
        pos = world.positions.astype(np.intp)
        if out is None:
            out = np.empty((B, N, self.obs_dim), dtype=np.float32)
        rep = 1.0 if rep is None else np.asarray(rep, dtype=np.float32).reshape(-1)
        sc = _scalars(pos.reshape(-1, 2), world.targets.reshape(-1, 2), world.energy.reshape(-1), rep, world.G)
        out[..., :N_SCALARS] = sc.reshape(B, N, -1)
        present = world.alive & world.enabled & ~world.arrived if N > 1 else None
        if self.use_tables:
            self._windows_from_tables(world, pos, present)
        else:
            self._windows_from_grid(world, pos, present)
        out[..., N_SCALARS:] = self._chan.reshape(B, N, -1)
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
    out[:N_SCALARS] = _scalars(np.array([[x, y]]), np.array([[int(goal[0]), int(goal[1])]]), energy,
                               1.0 if rep is None else rep, g)[0]
    out[N_SCALARS:] = window.reshape(-1)
    return out

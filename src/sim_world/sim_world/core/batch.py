"""The grid-world dynamics of Sections 5.1-5.2 for B environments x N UAVs, as numpy array ops.

One step has no Python loop over environments or UAVs; B = 1 is the single-episode API.
Rules (docs/simulator.md has the full text):
- An active UAV (alive, enabled by the caller, not yet at its target, env not timed out)
  executes its action. An unreliable UAV's action is first replaced, with probability
  unreliable_action_noise, by the uniform random action pre-drawn for that tick.
- Off-grid move: clipped, the UAV stays in place (`clipped`, not a collision).
- Obstacle cell: a collision event; "bounce" = stay in place and go on, "terminal" = stay
  in place and stop for the rest of the episode.
- Hard restricted cell: move rejected (stay in place), flagged `entered_restricted`;
  penalty restricted cell: move made, flagged `entered_restricted`.
- Every executed action drains cost/capacity of normalized energy (straight 1, diagonal
  sqrt 2 units), clipped moves and bounces included; at zero energy the UAV stops.
- Reached: after the move the UAV lies within target_radius (Euclidean) of its target; it
  then stops until the caller gives it a new target. An unreliable UAV's delivery fails on
  arrival with probability unreliable_delivery_failure (`delivery_failed`).
- Dropout: at tick t >= dropout_tick the UAV leaves before acting and never returns.
- Conflict: two or more UAVs that acted this step share a cell; `conflicts` counts pairs.
"""
from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from .actions import energy_costs, moves
from .distance import distance_fields

OBSTACLE, OFF_GRID, HARD, PENALTY = 1, 2, 4, 8
_BLOCKING = OBSTACLE | OFF_GRID | HARD
_EMPTY_EPS = 1e-6  # energy below this is zero (float32 rounding of many drains)


@dataclass
class StepInfo:
    """What happened in one step; per-UAV arrays are (B, N), per-env arrays (B,)."""

    actions: np.ndarray          # actions executed (after unreliable-action replacement)
    acted: np.ndarray            # UAV was active and executed an action
    noise_replaced: np.ndarray   # action replaced by the unreliable-UAV noise
    moved: np.ndarray            # changed cell
    collided: np.ndarray         # tried to enter an obstacle (collision event)
    clipped: np.ndarray          # tried to leave the grid (stayed in place)
    entered_restricted: np.ndarray  # tried (hard) or made (penalty) a move into a restricted cell
    energy_drained: np.ndarray   # dE_t, float32, normalized by the UAV's capacity
    reached: np.ndarray          # arrived within target_radius of its target this step
    delivery_failed: np.ndarray  # arrived, but the (unreliable) delivery failed
    out_of_energy: np.ndarray    # energy hit zero this step (UAV stops)
    crashed: np.ndarray          # terminal collision this step (UAV stops)
    dropped: np.ndarray          # left by dropout at this tick
    conflict: np.ndarray         # shares its cell with another UAV that acted
    conflicts: np.ndarray        # (B,) int: UAV pairs sharing a cell this step
    timeout: np.ndarray          # (B,) tick reached t_max
    all_stopped: np.ndarray      # (B,) no UAV is active any more
    done: np.ndarray             # (B,) timeout | all_stopped


class BatchWorld:
    """B environments x N UAVs built from EpisodeSpecs (same G, N and action set in all)."""

    def __init__(self, specs) -> None:
        specs = list(specs)
        if not specs:
            raise ValueError("specs: need at least one EpisodeSpec")
        c0 = specs[0].config
        self.B, self.N, self.G = len(specs), specs[0].n_uavs, c0.grid_size
        self.action_set = c0.action_set
        self.T = max(s.config.t_max for s in specs)
        self.P = self.G + 2
        self.PP = self.P * self.P
        B, N, P = self.B, self.N, self.P
        d = moves(self.action_set)
        self._delta = (d[:, 0] * P + d[:, 1]).astype(np.int32)
        self._cost = energy_costs(self.action_set).astype(np.float32)
        bidx = np.arange(B, dtype=np.int32)[:, None]
        bn = bidx * N + np.arange(N, dtype=np.int32)[None, :]
        self._boff = bidx * np.int32(self.PP)
        self._reach_off = (bn * self.PP - self._boff).astype(np.int32)
        self._noise_off = bn.astype(np.int32)  # stress arrays are (T, B*N): one tick is contiguous
        self._cells = np.zeros(B * self.PP, dtype=np.uint8)
        self._noise_u = np.ones(B * N * self.T, dtype=np.float32)
        self._noise_a = np.zeros(B * N * self.T, dtype=np.int8)
        self._deliv_u = np.ones(B * N * self.T, dtype=np.float32)
        self._reach = None  # (B*N*PP) bool, only once some target_radius > 0
        z = lambda dt: np.zeros((B, N), dtype=dt)  # noqa: E731
        self._gpos, self._tgt_gpos = z(np.int32), z(np.int32)
        self.targets, self.target_radius = np.zeros((B, N, 2), dtype=np.int32), z(np.float32)
        self.energy, self._inv_cap, self.capacity = z(np.float32), z(np.float32), z(np.float64)
        self.alive, self.enabled, self.arrived, self.unreliable = z(bool), z(bool), z(bool), z(bool)
        self.dropout_tick = z(np.int32)
        self.collisions, self.clipped_moves, self.restricted_entries = z(np.int32), z(np.int32), z(np.int32)
        self.steps, self.reach_tick = z(np.int32), z(np.int32)
        self.conflicts, self.tick = np.zeros(B, np.int32), np.zeros(B, np.int32)
        self.t_max = np.zeros(B, np.int32)
        self._p_noise, self._p_fail = np.zeros((B, 1), np.float32), np.zeros((B, N), np.float32)
        self._terminal = np.zeros((B, 1), bool)
        self.specs = [None] * B
        self.map_epoch = np.zeros(B, np.int64)  # bumped per env on every reset: observers re-read its map
        self._pair_i, self._pair_j = (x.astype(np.intp) for x in np.triu_indices(N, 1))
        self._pair_inc = np.zeros((len(self._pair_i), N), np.float32)
        self._pair_inc[np.arange(len(self._pair_i)), self._pair_i] = 1
        self._pair_inc[np.arange(len(self._pair_i)), self._pair_j] = 1
        self.reset(specs)

    # ----------------------------------------------------------------- reset
    def reset(self, specs) -> None:
        """Start every environment on a new spec (list of B EpisodeSpecs)."""
        specs = list(specs)
        if len(specs) != self.B:
            raise ValueError(f"specs: need {self.B} EpisodeSpecs, got {len(specs)}")
        self.reset_envs(np.arange(self.B), specs)

    def reset_envs(self, env_ids, specs) -> None:
        """Restart the listed environments on new specs (the others are untouched)."""
        env_ids = np.asarray(env_ids, dtype=np.int64).reshape(-1)
        specs = list(specs)
        if len(specs) != len(env_ids):
            raise ValueError("specs: need one EpisodeSpec per env id")
        G, N, P = self.G, self.N, self.P
        cells = self._cells.reshape(self.B, P, P)
        nu, na, du = (a.reshape(self.T, self.B, N) for a in (self._noise_u, self._noise_a, self._deliv_u))
        for b, s in zip(env_ids.tolist(), specs):  # reset may loop; step never does
            c = s.config
            if c.grid_size != G or s.n_uavs != N or c.action_set != self.action_set or c.t_max > self.T:
                raise ValueError("specs: grid_size, n_uavs and action_set must match the batch, "
                                 f"t_max <= {self.T}")
            gm = s.grid
            flags = np.full((P, P), OFF_GRID, dtype=np.uint8)
            inner = np.where(gm.obstacles, OBSTACLE, 0).astype(np.uint8)
            inner |= np.where(gm.restricted, HARD if gm.restricted_mode == "hard" else PENALTY, 0).astype(np.uint8)
            flags[1:-1, 1:-1] = inner
            cells[b] = flags
            self.specs[b] = s
            self.map_epoch[b] += 1
            self._gpos[b] = b * self.PP + (s.starts[:, 0] + 1) * P + s.starts[:, 1] + 1
            cap = s.energy_capacity
            self.capacity[b], self._inv_cap[b], self.energy[b] = cap, 1.0 / cap, 1.0
            self.alive[b], self.enabled[b], self.arrived[b] = True, True, False
            self.unreliable[b] = s.unreliable
            self.dropout_tick[b] = np.minimum(s.dropout_tick, 2**31 - 1)
            t = c.t_max
            nu[:t, b], na[:t, b], du[:t, b] = s.noise_u.T, s.noise_action.T, s.delivery_u.T
            self.t_max[b] = t
            self._p_noise[b] = c.unreliable_action_noise
            self._p_fail[b] = (c.unreliable_delivery_failure if s.delivery_failure is None
                               else s.delivery_failure)   # per UAV in a campaign
            self._terminal[b] = c.collision_mode == "terminal"
            for arr in (self.collisions, self.clipped_moves, self.restricted_entries, self.steps):
                arr[b] = 0
            self.conflicts[b], self.tick[b] = 0, 0
        self._any_unrel = bool(self.unreliable.any())
        self._any_drop = bool((self.dropout_tick < 2**31 - 1).any())
        # default target: the disaster region (the paper's success criterion)
        centers = np.array([self.specs[b].grid.region_center for b in env_ids.tolist()], dtype=np.int32)
        radii = np.array([self.specs[b].grid.region_radius for b in env_ids.tolist()], dtype=np.float32)
        k = len(env_ids)
        self.set_targets(np.repeat(centers, N, axis=0), np.repeat(radii, N),
                         env_ids=np.repeat(env_ids, N), uav_ids=np.tile(np.arange(N), k))
        self._dist_cache = None

    # ------------------------------------------------------------- control
    def set_targets(self, targets, radius=0.0, env_ids=None, uav_ids=None) -> None:
        """Give UAVs new target cells (re-dispatch); clears their `arrived` flag.

        Without ids: targets (B, N, 2), radius scalar or (B, N). With env_ids/uav_ids (K,):
        targets (K, 2), radius scalar or (K,).
        """
        if env_ids is None:
            env_ids, uav_ids = np.divmod(np.arange(self.B * self.N), self.N)
        env_ids = np.asarray(env_ids, dtype=np.int64).reshape(-1)
        uav_ids = np.asarray(uav_ids, dtype=np.int64).reshape(-1)
        tg = np.asarray(targets, dtype=np.int64).reshape(-1, 2)
        rad = np.broadcast_to(np.asarray(radius, dtype=np.float32), env_ids.shape)
        if tg.shape[0] != env_ids.shape[0] or uav_ids.shape != env_ids.shape:
            raise ValueError("targets: need one (x, y) cell per (env_id, uav_id)")
        if ((tg < 0) | (tg >= self.G)).any():
            raise ValueError(f"targets: cells must lie in [0, {self.G - 1}]^2")
        if (rad < 0).any():
            raise ValueError("radius: must be >= 0")
        self.targets[env_ids, uav_ids] = tg
        self.target_radius[env_ids, uav_ids] = rad
        self._tgt_gpos[env_ids, uav_ids] = env_ids * self.PP + (tg[:, 0] + 1) * self.P + tg[:, 1] + 1
        self.arrived[env_ids, uav_ids] = False
        self.reach_tick[env_ids, uav_ids] = -1
        if self._reach is not None or (rad > 0).any():
            self._build_reach(env_ids, uav_ids)
        self._dist_cache = None

    def _build_reach(self, env_ids, uav_ids) -> None:
        if self._reach is None:  # first radius > 0: mask for every pair
            self._reach = np.zeros(self.B * self.N * self.PP, dtype=bool)
            env_ids, uav_ids = np.divmod(np.arange(self.B * self.N), self.N)
        c = np.arange(self.P) - 1
        tx, ty = self.targets[env_ids, uav_ids].T
        r2 = self.target_radius[env_ids, uav_ids].astype(np.float64) ** 2 + 1e-9
        d2 = (c[None, :, None] - tx[:, None, None]) ** 2 + (c[None, None, :] - ty[:, None, None]) ** 2
        mask = d2 <= r2[:, None, None]
        mask[:, [0, -1], :] = False
        mask[:, :, [0, -1]] = False
        self._reach.reshape(-1, self.PP)[env_ids * self.N + uav_ids] = mask.reshape(len(env_ids), -1)

    def set_enabled(self, mask) -> None:
        """(B, N) bool: which UAVs the caller lets fly (idle pool members are disabled)."""
        self.enabled[...] = np.asarray(mask, dtype=bool)

    def activate(self, env_ids, uav_ids) -> None:
        self.enabled[np.asarray(env_ids), np.asarray(uav_ids)] = True

    def deactivate(self, env_ids, uav_ids) -> None:
        self.enabled[np.asarray(env_ids), np.asarray(uav_ids)] = False

    # ---------------------------------------------------------------- state
    @property
    def positions(self) -> np.ndarray:
        """(B, N, 2) int32 cells (x, y)."""
        local = self._gpos - self._boff
        return np.stack((local // self.P - 1, local % self.P - 1), axis=-1)

    def cells_of(self, b: int) -> list:
        """The (x, y) cells of env b alone, as Python ints (a lockstep driver reads one row per
        episode and tick: a few UAVs, where numpy's per-call cost would dominate)."""
        P, off = self.P, b * self.PP + self.P + 1   # a cell (x, y) sits at off + x P + y
        return [divmod(g - off, P) for g in self._gpos[b].tolist()]

    def observed(self, targets: np.ndarray, present: np.ndarray):
        """What the observation builder reads of this world, with each UAV's local goal as its
        target and `present` (B, N) as the UAVs in the air (the agents' view of this tick)."""
        return SimpleNamespace(B=self.B, N=self.N, G=self.G, positions=self.positions,
                               targets=targets, energy=self.energy, alive=present,
                               enabled=np.ones_like(present), arrived=np.zeros_like(present),
                               blocked=self.blocked, map_epoch=self.map_epoch,
                               cell_flags=self.cell_flags)

    @property
    def active(self) -> np.ndarray:
        """(B, N) bool: would act on the next step."""
        return self.alive & self.enabled & ~self.arrived & (self.tick < self.t_max)[:, None]

    def _grid_flags(self) -> np.ndarray:
        return self._cells.reshape(self.B, self.P, self.P)[:, 1:-1, 1:-1]

    def cell_flags(self, env_ids) -> np.ndarray:
        """(K, G, G) uint8 cell flags (OBSTACLE / HARD / PENALTY bits) of the listed envs."""
        return self._grid_flags()[np.asarray(env_ids, dtype=np.int64)]

    @property
    def obstacles(self) -> np.ndarray:
        return (self._grid_flags() & OBSTACLE) != 0

    @property
    def blocked(self) -> np.ndarray:
        """(B, G, G) bool: obstacles and hard restricted cells."""
        return (self._grid_flags() & (OBSTACLE | HARD)) != 0

    @property
    def penalty(self) -> np.ndarray:
        """(B, G, G) bool: penalty restricted cells (enterable at a cost)."""
        return (self._grid_flags() & PENALTY) != 0

    @property
    def energy_left(self) -> np.ndarray:
        return self.energy

    def distance_fields(self) -> np.ndarray:
        """(B, N, G, G) int32 BFS distance of every cell to each UAV's target on the static map.

        Cached until the targets or maps change; one field per distinct (env, target).
        """
        if self._dist_cache is None:
            key = (np.arange(self.B)[:, None] * self.G * self.G
                   + self.targets[..., 0] * self.G + self.targets[..., 1]).reshape(-1)
            uniq, inv = np.unique(key, return_inverse=True)
            b, cell = np.divmod(uniq, self.G * self.G)
            fields = distance_fields(~self.blocked[b], np.stack(np.divmod(cell, self.G), axis=1),
                                     self.action_set)
            self._dist_cache = fields[inv].reshape(self.B, self.N, self.G, self.G)
        return self._dist_cache

    # ----------------------------------------------------------------- step
    def step(self, actions) -> StepInfo:
        """Advance every environment one tick; actions (B, N) ints of the action set."""
        a = np.asarray(actions)
        if a.shape != (self.B, self.N):
            raise ValueError(f"actions: shape must be {(self.B, self.N)}, got {a.shape}")
        if a.dtype.kind not in "iu" or a.min() < 0 or a.max() >= self.action_set:
            raise ValueError(f"actions: ints in [0, {self.action_set - 1}]")
        running = self.tick < self.t_max
        alive = self.alive
        if self._any_drop:
            dropped = alive & (self.tick[:, None] >= self.dropout_tick)
            alive &= ~dropped
        else:
            dropped = np.zeros_like(alive)
        act = alive & self.enabled & ~self.arrived & running[:, None]
        if self._any_unrel:
            nidx = self._noise_off + (np.minimum(self.tick, self.T - 1) * (self.B * self.N))[:, None]
            replaced = act & self.unreliable & (self._noise_u[nidx] < self._p_noise)
            a = np.where(replaced, self._noise_a[nidx], a)
        else:
            replaced = np.zeros_like(act)
        new = self._gpos + self._delta[a]
        flag = self._cells[new]
        moved = act & ((flag & _BLOCKING) == 0)
        collided = act & ((flag & OBSTACLE) != 0)
        clipped = act & ((flag & OFF_GRID) != 0)
        restricted = act & ((flag & (HARD | PENALTY)) != 0)
        np.copyto(self._gpos, new, where=moved)
        drain = self._cost[a] * self._inv_cap
        drain *= act
        np.minimum(drain, self.energy, out=drain)
        self.energy -= drain
        empty = act & (self.energy <= _EMPTY_EPS)
        self.energy[empty] = 0.0
        if self._reach is None:
            reached = act & (self._gpos == self._tgt_gpos)
        else:
            reached = act & self._reach[self._gpos + self._reach_off]
        self.arrived |= reached
        crashed = collided & self._terminal
        alive &= ~(empty | crashed)
        self.collisions += collided
        self.clipped_moves += clipped
        self.restricted_entries += restricted
        self.steps += act
        self.tick += running
        np.copyto(self.reach_tick, self.tick[:, None], where=reached)
        if self._any_unrel:
            failed = reached & self.unreliable & (self._deliv_u[nidx] < self._p_fail)
        else:
            failed = np.zeros_like(reached)
        conflict, pairs = self._conflicts(act)
        self.conflicts += pairs
        timeout = self.tick >= self.t_max
        stopped = ~(alive & self.enabled & ~self.arrived).any(axis=1)
        return StepInfo(a, act, replaced, moved, collided, clipped, restricted, drain, reached, failed,
                        empty, crashed, dropped, conflict, pairs, timeout, stopped, timeout | stopped)

    def _conflicts(self, act: np.ndarray):
        """Per-UAV conflict flags and per-env pair counts among UAVs that acted."""
        B, N = self.B, self.N
        if N == 1:
            return np.zeros((B, 1), bool), np.zeros(B, np.int32)
        # non-acting UAVs get distinct negative codes so they never match
        code = np.where(act, self._gpos, -1 - np.arange(N, dtype=np.int32))
        if N <= 16:  # all N(N-1)/2 pairs at once; an incidence matmul gives per-UAV flags
            eq = (code[:, self._pair_i] == code[:, self._pair_j]).astype(np.float32)
            hits = eq @ self._pair_inc
            return hits > 0, eq.sum(axis=1, dtype=np.float32).astype(np.int32)
        order = np.argsort(code, axis=1, kind="stable")
        s = np.take_along_axis(code, order, axis=1)
        flag_sorted = np.zeros((B, N), bool)
        pairs = np.zeros(B, np.int32)
        d = 1
        while d < N:  # runs of equal cells are contiguous: stops at the largest occupancy
            eq = s[:, d:] == s[:, :-d]
            if not eq.any():
                break
            pairs += eq.sum(axis=1, dtype=np.int32)
            flag_sorted[:, d:] |= eq
            flag_sorted[:, :-d] |= eq
            d += 1
        conflict = np.empty_like(flag_sorted)
        np.put_along_axis(conflict, order, flag_sorted, axis=1)
        return conflict, pairs

"""The baselines every learned policy is shown beside (same act()/action_set as Policy).

- greedy_direction: from the `local` observation only, the free move (not blocked, no UAV in
  the air there) that leaves the UAV nearest (Euclidean) to its local goal.
- greedy_geodesic: argmax of the `bfs_oracle` progress entries, i.e. a step along the BFS
  shortest path the edge hands over (the oracle that mode contains).
- random: a uniform action from a seeded generator.
Ties go to the lowest action index (MOVE_NAMES order).
"""
from __future__ import annotations

import numpy as np

from sim_world.core.actions import moves
from sim_world.core.observation import DEFAULT_RADIUS, ObservationSpec
from sim_world.core.observation.local import CHANNELS, N_SCALARS
from uav_crowd_common.seeding import rng_for

_PROGRESS = 24  # first progress_<dir> entry of bfs_oracle (observation/bfs_oracle.py)


class Baseline:
    """A policy that reads one observation mode and needs no checkpoint."""

    name = ""

    def __init__(self, spec: ObservationSpec):
        if spec.action_set is None:
            raise ValueError("action_set: a baseline needs 4 or 8")
        self.obs_spec, self.action_set = spec, spec.action_set
        self.obs_dim, self.n_actions, self.algo = spec.obs_dim, spec.action_set, "baseline"
        self.meta = {"algo": "baseline", "name": self.name, "action_set": self.action_set, **spec.to_meta()}

    def _choose(self, obs: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def act(self, obs):
        """int for one (obs_dim,) observation, (B,) int64 for (B, obs_dim)."""
        o = np.asarray(obs, dtype=np.float32)
        if o.shape[-1] != self.obs_dim or o.ndim not in (1, 2):
            raise ValueError(f"obs: shape must be ({self.obs_dim},) or (B, {self.obs_dim}), got {o.shape}")
        a = self._choose(o.reshape(-1, self.obs_dim)).astype(np.int64)
        return int(a[0]) if o.ndim == 1 else a


class GreedyDirection(Baseline):
    name = "greedy_direction"

    def __init__(self, action_set: int = 8, radius: int = DEFAULT_RADIUS):
        super().__init__(ObservationSpec("local", radius, action_set))
        r, w = self.obs_spec.radius, 2 * self.obs_spec.radius + 1
        self._moves = moves(action_set).astype(np.float64)
        k = ((self._moves[:, 0] + r) * w + (self._moves[:, 1] + r)).astype(np.intp)
        self._blocked = N_SCALARS + CHANNELS.index("blocked") * w * w + k
        self._uav = N_SCALARS + CHANNELS.index("uav") * w * w + k

    def _choose(self, obs):
        goal = np.rint(obs[:, 4:6] / obs[:, 8:9])  # goal offset in cells
        rest = goal[:, None, :] - self._moves[None]
        d2 = (rest**2).sum(-1)
        taken = (obs[:, self._blocked] > 0) | (obs[:, self._uav] > 0)
        d2 = np.where(taken & ~taken.all(axis=1, keepdims=True), np.inf, d2)
        return np.argmin(d2, axis=1)


class GreedyGeodesic(Baseline):
    name = "greedy_geodesic"

    def __init__(self, action_set: int = 8):
        super().__init__(ObservationSpec("bfs_oracle", action_set=action_set))

    def _choose(self, obs):
        return np.argmax(obs[:, _PROGRESS:_PROGRESS + self.action_set], axis=1)


class RandomPolicy(Baseline):
    name = "random"

    def __init__(self, action_set: int = 8, seed: int = 0, spec: ObservationSpec | None = None):
        spec = spec or ObservationSpec("bfs_oracle")
        super().__init__(ObservationSpec(spec.mode, spec.radius, action_set))
        self.rng = rng_for(seed, 0, "random_policy")

    def _choose(self, obs):
        return self.rng.integers(0, self.action_set, len(obs))


BASELINES = {"greedy_direction": GreedyDirection, "greedy_geodesic": GreedyGeodesic, "random": RandomPolicy}


def make_baseline(name: str, action_set: int = 8, radius: int = DEFAULT_RADIUS, seed: int = 0,
                  mode: str | None = None) -> Baseline:
    """A baseline by name; radius applies to the local mode, seed and mode to random."""
    if name == "greedy_direction":
        return GreedyDirection(action_set, radius)
    if name == "greedy_geodesic":
        return GreedyGeodesic(action_set)
    if name == "random":
        return RandomPolicy(action_set, seed, ObservationSpec(mode or "bfs_oracle", radius))
    raise ValueError(f"policy: {name!r} is not a baseline {tuple(BASELINES)}")

"""The training view of the world: B parallel BatchWorld envs x N UAVs as B*N flat streams.

Maps come from a pool drawn once (sample_episode under the training seed, episode indices
0 .. pool_size-1) with their BFS distance fields precomputed, so a reset is an array copy
and never a fresh BFS. Held-out evaluation uses other seeds (see evaluation.py).
Every stream is one UAV; `mask` says which streams acted this step (a UAV that already
arrived waits, untrained, until its env resets).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from sim_world.core.batch import BatchWorld
from sim_world.core.config import ScenarioConfig
from sim_world.core.distance import distance_fields
from sim_world.core.observation import build_observations
from sim_world.core.reward import RewardWeights, step_reward
from sim_world.core.scenario import FixedMap, sample_episode

# The run's reward weights (Table 2 asks for them): the paper's four terms plus
# potential-based shaping on the BFS distance (keeps the optimal policy, Ng et al. 1999).
TRAIN_WEIGHTS = RewardWeights(w_succ=10.0, w_step=0.05, w_col=1.0, w_energy=1.0,
                              w_restricted=1.0, shaping=1.0, gamma=0.99)
W_CONFLICT = 0.5  # cooperative runs: penalty per UAV sharing its cell with another


@dataclass
class EpisodeStats:
    """Finished episodes of one step: unshaped return (mean over UAVs) and success fraction."""

    returns: np.ndarray
    success: np.ndarray


def draw_pool(source, seed: int, count: int, start: int = 0) -> list:
    """Episodes start .. start+count-1 of a config or fixed map under one seed."""
    return [sample_episode(source, seed, start + i) for i in range(count)]


class TrainEnv:
    """B envs x N UAVs on a pool of maps; reset(), step(actions) with flat (B*N,) arrays."""

    def __init__(self, source, n_envs: int, seed: int, pool_size: int = 1024,
                 weights: RewardWeights = TRAIN_WEIGHTS, w_conflict: float = W_CONFLICT):
        if n_envs < 1 or pool_size < 1:
            raise ValueError("n_envs and pool_size must be >= 1")
        if not isinstance(source, (ScenarioConfig, FixedMap)):
            raise ValueError(f"source: must be a ScenarioConfig or FixedMap, got {type(source).__name__}")
        self.pool = draw_pool(source, seed, pool_size)
        blocked = np.stack([s.grid.blocked() for s in self.pool])
        centers = np.array([s.grid.region_center for s in self.pool])
        self.action_set = self.pool[0].config.action_set
        self.fields = distance_fields(~blocked, centers, self.action_set)  # (P, G, G)
        self.rng = np.random.default_rng(seed)
        self.B, self.N = n_envs, self.pool[0].n_uavs
        self.weights, self.w_conflict = weights, w_conflict
        self.idx = self.rng.integers(0, pool_size, n_envs)
        self.world = BatchWorld([self.pool[i] for i in self.idx])
        self.G = self.world.G
        self._ret = np.zeros(self.B)

    @property
    def n_streams(self) -> int:
        return self.B * self.N

    def _dist_fields(self) -> np.ndarray:
        return np.broadcast_to(self.fields[self.idx][:, None], (self.B, self.N, self.G, self.G))

    def _geodesic(self) -> np.ndarray:
        pos = self.world.positions
        d = self.fields[self.idx[:, None], pos[..., 0], pos[..., 1]].astype(np.float64)
        return np.minimum(d, 4 * self.G)  # never UNREACHABLE-sized potentials

    def observe(self) -> np.ndarray:
        return build_observations(self.world, self._dist_fields()).reshape(self.n_streams, -1)

    def reset(self) -> np.ndarray:
        self._ret[:] = 0.0
        return self.observe()

    def step(self, actions: np.ndarray):
        """Returns obs, reward, done, mask, final_obs, stats (all per stream, flat).

        done: the stream's UAV will not act again this episode (terminated or env over);
        timeout: env ended by T_max (truncation); final_obs: obs before any reset.
        """
        w = self.world
        d0 = self._geodesic()
        info = w.step(np.asarray(actions, dtype=np.int64).reshape(self.B, self.N))
        d1 = self._geodesic()
        r = step_reward(info, self.weights, d0, d1, scale=1.0)
        raw = step_reward(info, replace(self.weights, shaping=0.0))
        if self.N > 1 and self.w_conflict:
            r = r - self.w_conflict * (info.conflict & info.acted)
        mask = info.acted.reshape(-1)
        self._ret += raw.sum(axis=1) / self.N
        env_done = info.done
        done = (info.acted & ~w.active) | env_done[:, None]
        final_obs = self.observe()
        timeout = np.repeat(info.timeout & ~info.all_stopped, self.N)
        ended = np.flatnonzero(env_done)
        stats = EpisodeStats(self._ret[ended].copy(), w.arrived[ended].mean(axis=1))
        obs = final_obs
        if len(ended):
            self._ret[ended] = 0.0
            self.idx[ended] = self.rng.integers(0, len(self.pool), len(ended))
            w.reset_envs(ended, [self.pool[i] for i in self.idx[ended]])
            obs = self.observe()
        return obs, r.reshape(-1), done.reshape(-1), mask, final_obs, timeout, stats


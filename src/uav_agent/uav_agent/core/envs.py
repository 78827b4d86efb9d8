"""The training view of the world: B parallel BatchWorld envs x N UAVs as B*N flat streams.

Maps come from a pool (sample_episode under the training seed, episode indices
0 .. pool_size-1) with their BFS distance fields precomputed, so a reset is an array copy
and never a fresh BFS. Only the first pool_start maps are drawn up front; the pool then
grows by pool_growth maps every grow_every vector steps until it holds pool_size, so training
starts at once and the draw cost is spread thinly over the run (same maps in the end, same seed ->
same run). Held-out evaluation uses other seeds (see evaluation.py).
Every stream is one UAV; `mask` says which streams acted this step (a UAV that already
arrived waits, untrained, until its env resets).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from sim_world.core.batch import BatchWorld
from sim_world.core.config import ScenarioConfig
from sim_world.core.distance import distance_fields
from sim_world.core.observation import ObservationSpec, build_observations, observer_for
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
                 weights: RewardWeights = TRAIN_WEIGHTS, w_conflict: float = W_CONFLICT,
                 pool_start: int = 64, pool_growth: int = 1, grow_every: int = 1,
                 obs_spec: ObservationSpec = ObservationSpec()):
        if n_envs < 1 or pool_size < 1:
            raise ValueError("n_envs and pool_size must be >= 1")
        if pool_start < 1 or pool_growth < 0 or grow_every < 1:
            raise ValueError("pool_start and grow_every must be >= 1 and pool_growth >= 0")
        if not isinstance(source, (ScenarioConfig, FixedMap)):
            raise ValueError(f"source: must be a ScenarioConfig or FixedMap, got {type(source).__name__}")
        self.source, self.seed = source, seed
        self.pool_size, self.pool_growth, self.grow_every = pool_size, pool_growth, grow_every
        self._steps = 0
        self.pool, self.fields = [], None
        self._grow(min(pool_start, pool_size))
        self.action_set = self.pool[0].config.action_set
        self.rng = np.random.default_rng(seed)
        self.B, self.N = n_envs, self.pool[0].n_uavs
        self.weights, self.w_conflict = weights, w_conflict
        self.idx = self.rng.integers(0, len(self.pool), n_envs)
        self.world = BatchWorld([self.pool[i] for i in self.idx])
        self.G = self.world.G
        self._ret = np.zeros(self.B)
        self.obs_spec = obs_spec  # the mode the learner reads (the reward may use the geodesic)
        self._observer = observer_for(obs_spec)

    def _grow(self, count: int) -> None:
        """Draw the next `count` pool episodes and their distance fields."""
        new = draw_pool(self.source, self.seed, count, start=len(self.pool))
        blocked = np.stack([s.grid.blocked() for s in new])
        centers = np.array([s.grid.region_center for s in new])
        f = distance_fields(~blocked, centers, new[0].config.action_set)  # (count, G, G)
        if self.fields is None:  # room for the whole pool: growing never copies
            self.fields = np.empty((self.pool_size,) + f.shape[1:], f.dtype)
        self.fields[len(self.pool):len(self.pool) + count] = f
        self.pool += new

    @property
    def n_streams(self) -> int:
        return self.B * self.N

    def _dist_fields(self) -> np.ndarray:
        return np.broadcast_to(self.fields[self.idx][:, None], (self.B, self.N, self.G, self.G))

    def _geodesic(self) -> np.ndarray:
        pos = self.world.positions
        d = self.fields[self.idx[:, None], pos[..., 0], pos[..., 1]].astype(np.float64)
        return np.minimum(d, 4 * self.G)  # never UNREACHABLE-sized potentials

    @property
    def obs_dim(self) -> int:
        return self.obs_spec.obs_dim

    def observe(self) -> np.ndarray:
        if self._observer is not None:
            return self._observer(self.world).reshape(self.n_streams, -1)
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
        self._steps += 1
        if self.pool_growth and len(self.pool) < self.pool_size and self._steps % self.grow_every == 0:
            self._grow(min(self.pool_growth, self.pool_size - len(self.pool)))
        if len(ended):
            self._ret[ended] = 0.0
            self.idx[ended] = self.rng.integers(0, len(self.pool), len(ended))
            w.reset_envs(ended, [self.pool[i] for i in self.idx[ended]])
            obs = self.observe()
        return obs, r.reshape(-1), done.reshape(-1), mask, final_obs, timeout, stats


"""The training view of the world: B parallel BatchWorld envs x N UAVs as B*N flat streams.

Maps come from a pool (sample_episode under the training seed, episode indices
0 .. pool_size-1) with their BFS distance fields precomputed, so a reset is an array copy
and never a fresh BFS. Only the first pool_start maps are drawn up front; the pool then
grows by pool_growth maps every grow_every vector steps until it holds pool_size, so training
starts at once and the draw cost is spread thinly over the run (same maps in the end, same seed ->
same run). Held-out evaluation uses other seeds (see evaluation.py).
Every stream is one UAV; `mask` says which streams acted this step (a UAV that already
arrived waits, untrained, until its env resets).
source may be a tuple of configs (a mix of map families): pool map i comes from source
i mod len. guide_lookahead L > 0 (local mode): in a guide_share of the episodes each UAV
steers to the waypoint L cells along a BFS shortest path to its goal (the route rl_astar
flies, UavMission's local goal), so the policy learns to follow a planner's waypoints;
the reward is unchanged (reaching the task goal).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from sim_world.core.actions import moves
from sim_world.core.batch import BatchWorld
from sim_world.core.config import ScenarioConfig
from sim_world.core.distance import distance_fields
from sim_world.core.observation import ObservationSpec, build_observations, observer_for
from sim_world.core.reward import RewardWeights, potential_distance, step_reward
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
    """Episodes start .. start+count-1 of a config or fixed map (or of a tuple of configs,
    episode i from source i mod len) under one seed."""
    mix = source if isinstance(source, tuple) else (source,)
    return [sample_episode(mix[(start + i) % len(mix)], seed, start + i) for i in range(count)]


class TrainEnv:
    """B envs x N UAVs on a pool of maps; reset(), step(actions) with flat (B*N,) arrays."""

    def __init__(self, source, n_envs: int, seed: int, pool_size: int = 1024,
                 weights: RewardWeights = TRAIN_WEIGHTS, w_conflict: float = W_CONFLICT,
                 pool_start: int = 64, pool_growth: int = 1, grow_every: int = 1,
                 obs_spec: ObservationSpec = ObservationSpec(), guide_lookahead: int = 0,
                 guide_share: float = 0.5):
        if n_envs < 1 or pool_size < 1:
            raise ValueError("n_envs and pool_size must be >= 1")
        if pool_start < 1 or pool_growth < 0 or grow_every < 1:
            raise ValueError("pool_start and grow_every must be >= 1 and pool_growth >= 0")
        mix = source if isinstance(source, tuple) and source else (source,)
        if not all(isinstance(s, (ScenarioConfig, FixedMap)) for s in mix):
            raise ValueError(f"source: must be a ScenarioConfig, FixedMap or a tuple of them, got {source!r:.80}")
        if guide_lookahead < 0 or not 0.0 <= guide_share <= 1.0:
            raise ValueError(f"guide_lookahead: must be >= 0 and guide_share in [0, 1], got "
                             f"{guide_lookahead!r}, {guide_share!r}")
        if guide_lookahead and obs_spec.mode != "local":
            raise ValueError("guide_lookahead: waypoint guidance trains the local mode only")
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
        self.guide_lookahead, self.guide_share = int(guide_lookahead), float(guide_share)
        self._moves = moves(self.action_set).astype(np.int64)
        self.guided = self.rng.random(self.B) < guide_share if guide_lookahead else np.zeros(self.B, bool)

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
        return potential_distance(self.fields[self.idx[:, None], pos[..., 0], pos[..., 1]], self.G)

    @property
    def obs_dim(self) -> int:
        return self.obs_spec.obs_dim

    def _waypoints(self) -> np.ndarray:
        """(B, N, 2): the cell guide_lookahead steps down each UAV's distance field (a BFS
        shortest path to its goal), stopping where no neighbour is nearer."""
        w, G = self.world, self.G
        pad = np.full((self.B, G + 2, G + 2), np.iinfo(self.fields.dtype).max, self.fields.dtype)
        pad[:, 1:-1, 1:-1] = self.fields[self.idx]
        b = np.arange(self.B)[:, None]
        cur = w.positions.astype(np.int64)
        for _ in range(self.guide_lookahead):
            nb = cur[:, :, None, :] + self._moves[None, None]                    # (B, N, A, 2)
            d = pad[b[..., None], nb[..., 0] + 1, nb[..., 1] + 1]
            k = d.argmin(axis=-1)
            best = np.take_along_axis(nb, k[..., None, None], axis=2)[:, :, 0]
            nearer = np.take_along_axis(d, k[..., None], axis=2)[..., 0] < pad[b, cur[..., 0] + 1, cur[..., 1] + 1]
            cur = np.where(nearer[..., None], best, cur)
        return cur

    def observe(self) -> np.ndarray:
        w = self.world
        if self._observer is not None and self.guided.any():
            goals = np.where(self.guided[:, None, None], self._waypoints(), w.targets).astype(w.targets.dtype)
            return self._observer(w.observed(goals, w.alive & w.enabled & ~w.arrived)).reshape(self.n_streams, -1)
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
            if self.guide_lookahead:
                self.guided[ended] = self.rng.random(len(ended)) < self.guide_share
            w.reset_envs(ended, [self.pool[i] for i in self.idx[ended]])
            obs = self.observe()
        return obs, r.reshape(-1), done.reshape(-1), mask, final_obs, timeout, stats


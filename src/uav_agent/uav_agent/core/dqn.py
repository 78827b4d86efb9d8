"""Double DQN: replay buffer, target network, linear epsilon schedule, Huber TD loss, with
all B*N streams of TrainEnv stepped at once (one vector step = B*N transitions).
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import numpy as np
import torch
import torch.nn.functional as F

from sim_world.core.observation import ObservationSpec

from .envs import TrainEnv
from .networks import QNetwork


@dataclass
class DQNConfig:
    n_envs: int = 32
    total_steps: int = 300_000    # env transitions
    buffer_size: int = 100_000
    batch_size: int = 128
    lr: float = 7e-3              # with learning_starts 256: >= 0.95 held out after ~1k transitions
    lr_anneal: bool = True        # linear decay to 0: the late, near-greedy buffer cannot unlearn
    gamma: float = 0.99
    eps_start: float = 0.5        # the geodesic-progress features make greedy moves good early
    eps_end: float = 0.02
    eps_fraction: float = 0.3     # of total_steps spent annealing epsilon
    learning_starts: int = 256    # transitions before the first update
    updates_per_step: int = 1     # gradient steps per vector step
    target_every: int = 100       # gradient steps between target-network copies
    max_grad_norm: float = 10.0
    hidden: tuple = (64, 64)
    activation: str = "relu"
    pool_size: int = 1024
    pool_start: int = 16          # maps drawn up front; the rest one per pool_every vector steps
    pool_every: int = 2           # one new map per 64 transitions
    log_every: int = 4096         # transitions per history row
    seed: int = 0
    threads: int = 1
    obs_mode: str = "local"  # or "bfs_oracle" (observation/local.py, window radius obs_radius)
    obs_radius: int | None = None
    guide_lookahead: int = 0        # local mode: steer to the route's waypoint L ahead (envs.TrainEnv)
    guide_share: float = 0.5        # of the episodes, when guide_lookahead > 0
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["hidden"] = list(self.hidden)
        return d


class ReplayBuffer:
    """Ring buffer of (obs, action, reward, next_obs, terminal), one float32 row per
    transition so that a sample is a single gather."""

    def __init__(self, size: int, obs_dim: int):
        self.data = np.zeros((size, 2 * obs_dim + 3), np.float32)
        self.d = obs_dim
        self.size, self.ptr, self.full = size, 0, False

    def __len__(self) -> int:
        return self.size if self.full else self.ptr

    @property
    def act(self) -> np.ndarray:
        return self.data[:len(self), self.d].astype(np.int64)

    def add(self, obs, act, rew, next_obs, term) -> None:
        n, d = len(act), self.d
        i = (self.ptr + np.arange(n)) % self.size
        row = self.data[i]
        row[:, :d], row[:, d], row[:, d + 1], row[:, d + 2:2 * d + 2], row[:, -1] = obs, act, rew, next_obs, term
        self.data[i] = row
        self.full = self.full or self.ptr + n >= self.size
        self.ptr = (self.ptr + n) % self.size

    def sample(self, rng: np.random.Generator, k: int):
        d = self.d
        b = torch.from_numpy(self.data[rng.integers(0, len(self), k)])
        return b[:, :d], b[:, d].long(), b[:, d + 1], b[:, d + 2:2 * d + 2], b[:, -1]


def epsilon(cfg: DQNConfig, steps: int) -> float:
    """Linear anneal from eps_start to eps_end over eps_fraction of the run."""
    frac = min(1.0, steps / max(1.0, cfg.eps_fraction * cfg.total_steps))
    return cfg.eps_start * (1.0 - frac) + cfg.eps_end * frac


def train_dqn(env_source, cfg: DQNConfig, callback=None, stop=None):
    """Train; returns (q_network, history) like train_ppo (one row per log_every transitions)."""
    torch.manual_seed(cfg.seed)
    torch.set_num_threads(cfg.threads)
    rng = np.random.default_rng(cfg.seed)
    t0 = time.perf_counter()
    env = TrainEnv(env_source, cfg.n_envs, cfg.seed, cfg.pool_size, pool_start=cfg.pool_start,
                   grow_every=cfg.pool_every, obs_spec=ObservationSpec(cfg.obs_mode, cfg.obs_radius),
                   guide_lookahead=cfg.guide_lookahead, guide_share=cfg.guide_share)
    n_act = env.action_set
    q = QNetwork(env.obs_dim, n_act, cfg.hidden, cfg.activation)
    target = QNetwork(env.obs_dim, n_act, cfg.hidden, cfg.activation)
    target.load_state_dict(q.state_dict())
    opt = torch.optim.Adam(q.parameters(), lr=cfg.lr)
    buf = ReplayBuffer(cfg.buffer_size, env.obs_dim)
    obs = env.reset()
    steps, updates, next_log, it = 0, 0, cfg.log_every, 0
    rets, succ, losses, history = [], [], [], []
    while steps < cfg.total_steps:
        eps = epsilon(cfg, steps)
        if cfg.lr_anneal:
            for g in opt.param_groups:
                g["lr"] = cfg.lr * max(0.0, 1.0 - steps / cfg.total_steps)
        with torch.no_grad():
            greedy = q(torch.from_numpy(obs)).argmax(1).numpy()
        explore = rng.random(len(greedy)) < eps
        a = np.where(explore, rng.integers(0, n_act, len(greedy)), greedy)
        nxt, r, done, mask, final_obs, timeout, stats = env.step(a)
        keep = mask.astype(bool)
        # a timeout is a truncation: bootstrap through it
        buf.add(obs[keep], a[keep], r[keep], final_obs[keep], (done & ~timeout)[keep])
        obs = nxt
        steps += int(keep.sum())
        rets += stats.returns.tolist()
        succ += stats.success.tolist()
        if len(buf) >= cfg.learning_starts:
            for _ in range(cfg.updates_per_step):
                o, ac, rw, no, tm = buf.sample(rng, cfg.batch_size)
                with torch.no_grad():
                    best = q(no).argmax(1, keepdim=True)  # double DQN: online picks, target rates
                    y = rw + cfg.gamma * (1 - tm) * target(no).gather(1, best).squeeze(1)
                loss = F.smooth_l1_loss(q(o).gather(1, ac[:, None]).squeeze(1), y)
                opt.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(q.parameters(), cfg.max_grad_norm)
                opt.step()
                updates += 1
                losses.append(loss.item())
                if updates % cfg.target_every == 0:
                    target.load_state_dict(q.state_dict())
        if steps >= next_log:
            next_log += cfg.log_every
            row = {"iteration": it, "steps": steps, "wall_s": time.perf_counter() - t0,
                   "mean_return": float(np.mean(rets)) if rets else float("nan"),
                   "success": float(np.mean(succ)) if succ else float("nan"), "episodes": len(rets),
                   "loss": float(np.mean(losses)) if losses else float("nan"), "epsilon": eps}
            history.append(row)
            it += 1
            rets, succ, losses = [], [], []
            if callback is not None:
                callback(row, q)
            if stop is not None and stop(row, q):
                break
    return q, history

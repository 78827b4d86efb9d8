"""PPO (clipped surrogate, GAE, value loss, entropy bonus, minibatch epochs), CleanRL-style,
trained on TrainEnv (B parallel envs x N UAVs sharing one network: the cooperative variant
when N > 1; critic "team" gives it MAPPO's centralized critic).
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import numpy as np
import torch

from sim_world.core.observation import ObservationSpec

from .envs import TrainEnv
from .networks import ActorCritic


@dataclass
class PPOConfig:
    n_envs: int = 128
    rollout: int = 32           # steps per env per iteration
    total_steps: int = 300_000  # env transitions (streams x steps)
    lr: float = 3e-3            # annealed to 0; 1e-3 greedy success wobbled 0.8-0.95 early
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip: float = 0.2
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    epochs: int = 4
    minibatches: int = 4
    max_grad_norm: float = 0.5
    hidden: tuple = (64, 64)
    activation: str = "tanh"
    pool_size: int = 1024
    pool_start: int = 64        # maps drawn up front; the rest one per vector step
    seed: int = 0
    threads: int = 1
    obs_mode: str = "local"  # or "bfs_oracle" (observation/local.py, window radius obs_radius)
    obs_radius: int | None = None
    guide_lookahead: int = 0        # local mode: steer to the route's waypoint L ahead (envs.TrainEnv)
    guide_share: float = 0.5        # of the episodes, when guide_lookahead > 0
    critic: str = "local"           # or "team": MAPPO's centralized critic (team_view)
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["hidden"] = list(self.hidden)
        return d


CRITICS = ("local", "team")


def team_view(obs: np.ndarray, n_uavs: int) -> np.ndarray:
    """(S, D) streams, N UAVs per map in a row -> (S, N * D): each UAV's own observation, then
    its map-mates' in turn (i, i+1, ..., i-1): MAPPO's agent-specific global state, which the
    centralized critic reads while each actor still reads its own o_t only."""
    if n_uavs == 1:
        return obs
    s, d = obs.shape
    order = (np.arange(n_uavs)[:, None] + np.arange(n_uavs)[None, :]) % n_uavs
    return obs.reshape(-1, n_uavs, d)[:, order].reshape(s, n_uavs * d)


def gae(rewards, values, dones, last_value, gamma, lam):
    """Generalized advantage estimation over (T, S) arrays; done[t] cuts the bootstrap."""
    T = rewards.shape[0]
    adv = np.zeros_like(rewards)
    last = np.zeros(rewards.shape[1], dtype=np.float32)
    for t in reversed(range(T)):
        nxt = last_value if t == T - 1 else values[t + 1]
        nonterm = 1.0 - dones[t]
        delta = rewards[t] + gamma * nxt * nonterm - values[t]
        last = delta + gamma * lam * nonterm * last
        adv[t] = last
    return adv, adv + values


def train_ppo(env_source, cfg: PPOConfig, callback=None, stop=None):
    """Train; returns (model, history). history: one dict per iteration (mean return and
    success of the episodes finished in it, losses, steps, wall seconds).
    callback(it_row, model) after every iteration; stop(it_row, model) -> True ends early.
    """
    if cfg.critic not in CRITICS:
        raise ValueError(f"critic: must be one of {CRITICS}, got {cfg.critic!r}")
    torch.manual_seed(cfg.seed)
    torch.set_num_threads(cfg.threads)
    rng = np.random.default_rng(cfg.seed)
    t0 = time.perf_counter()
    env = TrainEnv(env_source, cfg.n_envs, cfg.seed, cfg.pool_size, pool_start=cfg.pool_start,
                   obs_spec=ObservationSpec(cfg.obs_mode, cfg.obs_radius),
                   guide_lookahead=cfg.guide_lookahead, guide_share=cfg.guide_share)
    S, T, D = env.n_streams, cfg.rollout, env.obs_dim
    team = cfg.critic == "team" and env.N > 1
    critic_in = (lambda o: team_view(o, env.N)) if team else (lambda o: o)  # noqa: E731
    model = ActorCritic(D, env.action_set, cfg.hidden, cfg.activation, D * env.N if team else None)
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr, eps=1e-5)
    obs_buf = np.zeros((T, S, D), np.float32)
    cobs_buf = np.zeros((T, S, D * env.N), np.float32) if team else obs_buf   # what the critic reads
    act_buf = np.zeros((T, S), np.int64)
    logp_buf, val_buf, rew_buf, done_buf, mask_buf = (np.zeros((T, S), np.float32) for _ in range(5))
    obs = env.reset()
    n_iter = max(1, cfg.total_steps // (S * T))
    history, steps = [], 0
    for it in range(n_iter):
        frac = 1.0 - it / n_iter
        for g in opt.param_groups:
            g["lr"] = frac * cfg.lr
        rets, succ = [], []
        for t in range(T):
            with torch.no_grad():
                ot = torch.from_numpy(obs)
                dist = model.dist(ot)
                a = dist.sample()
                cobs = critic_in(obs)
                val_buf[t] = model.value(torch.from_numpy(cobs)).numpy()
                logp_buf[t] = dist.log_prob(a).numpy()
            obs_buf[t], act_buf[t] = obs, a.numpy()
            if team:
                cobs_buf[t] = cobs
            obs, r, done, mask, _, _, stats = env.step(act_buf[t])
            rew_buf[t], done_buf[t], mask_buf[t] = r, done, mask
            rets += stats.returns.tolist()
            succ += stats.success.tolist()
        steps += int(mask_buf.sum())
        with torch.no_grad():
            last_v = model.value(torch.from_numpy(critic_in(obs))).numpy()
        adv, ret = gae(rew_buf, val_buf, done_buf, last_v, cfg.gamma, cfg.gae_lambda)
        keep = mask_buf.reshape(-1) > 0
        b_obs = torch.from_numpy(obs_buf.reshape(-1, D)[keep])
        b_cobs = torch.from_numpy(cobs_buf.reshape(len(keep), -1)[keep]) if team else b_obs
        b_act = torch.from_numpy(act_buf.reshape(-1)[keep])
        b_logp = torch.from_numpy(logp_buf.reshape(-1)[keep])
        b_adv = torch.from_numpy(adv.reshape(-1)[keep])
        b_adv = (b_adv - b_adv.mean()) / (b_adv.std(correction=0) + 1e-8)
        b_ret = torch.from_numpy(ret.reshape(-1)[keep])
        n = len(b_act)
        for _ in range(cfg.epochs):
            for i in np.array_split(rng.permutation(n), min(cfg.minibatches, n)):
                i = torch.from_numpy(i)
                dist = model.dist(b_obs[i])
                ratio = torch.exp(dist.log_prob(b_act[i]) - b_logp[i])
                a_ = b_adv[i]
                pg = torch.max(-a_ * ratio, -a_ * ratio.clamp(1 - cfg.clip, 1 + cfg.clip)).mean()
                v_loss = 0.5 * ((model.value(b_cobs[i]) - b_ret[i]) ** 2).mean()
                ent = dist.entropy().mean()
                loss = pg + cfg.vf_coef * v_loss - cfg.ent_coef * ent
                opt.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.max_grad_norm)
                opt.step()
        row = {"iteration": it, "steps": steps, "wall_s": time.perf_counter() - t0,
               "mean_return": float(np.mean(rets)) if rets else float("nan"),
               "success": float(np.mean(succ)) if succ else float("nan"), "episodes": len(rets),
               "pg_loss": pg.item(), "value_loss": v_loss.item(), "entropy": ent.item()}
        history.append(row)
        if callback is not None:
            callback(row, model)
        if stop is not None and stop(row, model):
            break
    return model, history

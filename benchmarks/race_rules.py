"""The rules of the training race (benchmarks/training_speed.py), pure logic, no timing:
when the held-out checks fall, when a run stops, how SB3's total_timesteps is sized to the
wall budget, and how the speedup is read off the two success curves.

A curve is a list of (training seconds, held-out success) at the checks, in time order.
"""
from __future__ import annotations

import math


class CheckSchedule:
    """Held-out checks after `first` s of training, then every max(first, share x the time
    so far): fine early, cheap late. One instance per run; both sides take the same rule."""

    def __init__(self, first: float, share: float = 0.1):
        if not first > 0 or not share >= 0:
            raise ValueError(f"first: must be > 0 and share >= 0, got {first!r}, {share!r}")
        self.first, self.share, self.next = float(first), float(share), float(first)

    def due(self, t: float) -> bool:
        return t >= self.next

    def checked(self, t: float) -> None:
        """A check ran at training time t: the next one falls a step later."""
        self.next = t + max(self.first, self.share * t)


def should_stop(t: float, budget_s: float, success: float | None) -> bool:
    """The same stop for both sides: the wall budget spent, or a check at success 1.0
    (nothing left to reach)."""
    return t >= budget_s or (success is not None and success >= 1.0)


def timesteps_for_budget(steps: int, seconds: float, budget_s: float, n_envs: int) -> int:
    """total_timesteps an SB3 run can do in budget_s at the rate it showed (steps in
    seconds), rounded up to whole vector steps: what its schedules (DQN's exploration
    fraction, any lr schedule) are fractions of."""
    if steps <= 0 or not seconds > 0 or not budget_s > 0 or n_envs < 1:
        raise ValueError(f"steps, seconds, budget_s, n_envs: must be > 0, got {steps!r}, {seconds!r}, "
                         f"{budget_s!r}, {n_envs!r}")
    return int(math.ceil(steps / seconds * budget_s / n_envs)) * n_envs


def best(curve: list) -> tuple:
    """(best success, training seconds at the first check that showed it)."""
    if not curve:
        raise ValueError("curve: no checks")
    top = max(s for _, s in curve)
    return top, next(t for t, s in curve if s >= top)


def time_to(curve: list, level: float) -> float | None:
    """Training seconds at the first check with success >= level (None: never)."""
    return next((t for t, s in curve if s >= level), None)


def speedup(sb3_curve: list, ours_curve: list) -> dict:
    """SB3's time to its best held-out success / ours to that same success. Ours never
    reaching it: speedup None (ours is not faster), with the level and both times."""
    level, t_sb3 = best(sb3_curve)
    t_ours = time_to(ours_curve, level)
    ratio = None if t_ours is None else t_sb3 / max(t_ours, 1e-9)
    return {"level": level, "sb3_s": t_sb3, "ours_s": t_ours, "speedup": ratio}


# SB3 as rl-baselines3-zoo tunes it (hyperparams/*.yml at DLR-RM/rl-baselines3-zoo 22e3ff2).
# PPO: the `minigrid-defaults` anchor (MiniGrid-Empty-Random-5x5-v0, which every MiniGrid
# entry inherits; normalize: true, n_envs 8). DQN: the zoo has no MiniGrid entry; its tuned
# MLP entries for discrete tasks, LunarLander-v3 and Acrobot-v1 (identical).
ZOO_PPO = {"entry": "ppo.yml MiniGrid-Empty-Random-5x5-v0 (&minigrid-defaults)", "n_envs": 8, "normalize": True,
           "n_steps": 128, "batch_size": 64, "gae_lambda": 0.95, "gamma": 0.99, "n_epochs": 10,
           "ent_coef": 0.0, "learning_rate": 2.5e-4, "clip_range": 0.2}
ZOO_DQN = {"entry": "dqn.yml LunarLander-v3 / Acrobot-v1 (tuned)", "learning_rate": 6.3e-4, "batch_size": 128,
           "buffer_size": 50_000, "learning_starts": 0, "gamma": 0.99, "target_update_interval": 250,
           "train_freq": 4, "gradient_steps": -1, "exploration_fraction": 0.12, "exploration_final_eps": 0.1}


def parse_changes(items) -> dict:
    """["dqn.gradient_steps=4", ...] -> {"dqn": {"gradient_steps": 4}}: JSON values, else text."""
    import json

    out = {"ppo": {}, "dqn": {}}
    for item in items:
        name, sep, value = item.partition("=")
        algo, dot, key = name.partition(".")
        if not sep or not dot or not key or algo not in out:
            raise ValueError(f"must be ppo.KEY=VALUE or dqn.KEY=VALUE, got {item!r}")
        try:
            out[algo][key] = json.loads(value)
        except ValueError:
            out[algo][key] = value
    return out


def sb3_hyperparameters(algo: str, n_envs: int, hidden, total_timesteps: int, changes: dict | None = None) -> dict:
    """The zoo entry adapted to the race: n_envs = ours; the network = ours (hidden sizes,
    tanh actor-critic / relu Q-net, where the zoo has SB3's 64x64 or 256x256 defaults);
    PPO's minibatch scaled with n_envs so an epoch keeps the zoo's minibatch count
    (n_steps x n_envs / batch_size = 16); DQN's gradient steps per call as at the zoo's one
    env (train_freq); total_timesteps = what the budget allows, so DQN's
    exploration_fraction is a fraction of the run it really gets. Plain values (no torch)."""
    if algo == "ppo":
        zoo = ZOO_PPO
        keep = ("n_steps", "gae_lambda", "gamma", "n_epochs", "ent_coef", "learning_rate", "clip_range")
        minibatches = zoo["n_steps"] * zoo["n_envs"] // zoo["batch_size"]
        hp = {k: zoo[k] for k in keep}
        hp["batch_size"] = max(1, zoo["n_steps"] * n_envs // minibatches)
        net = {"net_arch": {"pi": list(hidden), "vf": list(hidden)}, "activation": "tanh"}
    elif algo == "dqn":
        zoo = ZOO_DQN
        hp = {k: v for k, v in zoo.items() if k != "entry"}
        # gradient_steps -1 = as many as transitions collected: train_freq per call at the zoo's
        # one env, but train_freq x n_envs at ours (one update per transition, ~0.3k
        # transitions/s here). The count per call is kept instead, which SB3 reached success
        # 1.0 with; `--sb3 dqn.gradient_steps=-1` races the literal entry.
        hp["gradient_steps"] = hp["train_freq"]
        net = {"net_arch": list(hidden), "activation": "relu"}
    else:
        raise ValueError(f"algo: must be 'ppo' or 'dqn', got {algo!r}")
    unknown = sorted(set(changes or {}) - set(hp))
    if unknown:
        raise ValueError(f"changes: {unknown} are not hyperparameters of the {algo} entry ({sorted(hp)})")
    hp.update(changes or {})
    return {"zoo_entry": zoo["entry"], "changed": dict(changes or {}), "n_envs": int(n_envs), "normalize": bool(zoo.get("normalize", False)),
            "total_timesteps": int(total_timesteps), "hyperparameters": hp, "policy": net}


def speedups_at(sb3_curve: list, ours_curve: list, levels) -> dict:
    """{level: SB3's time to it / ours} for each level both reached (None where SB3 did,
    ours not; left out where SB3 never did): the whole curve, not the best point alone."""
    out = {}
    for level in levels:
        t_sb3, t_ours = time_to(sb3_curve, level), time_to(ours_curve, level)
        if t_sb3 is not None:
            out[level] = None if t_ours is None else round(t_sb3 / max(t_ours, 1e-9), 2)
    return out

"""One training run from plain arguments: config -> (network, history, meta), shared by the
train CLI, the figures mode and the benchmarks."""
from __future__ import annotations

import csv
import dataclasses
import pathlib
import platform

import torch

from sim_world.core.config import ScenarioConfig
from sim_world.core.observation import ObservationSpec
from sim_world.core.scenario import FixedMap
from uav_crowd_common.seeds import require

from .dqn import DQNConfig, train_dqn
from .ppo import PPOConfig, train_ppo

# steps that reach the quality targets with margin in well under a minute on 2 cores
DEFAULT_STEPS = {"ppo": 400_000, "dqn": 200_000}


def training_source(action_set: int, grid: int = 16, density: float = 0.15, n_uavs: int = 1,
                    scenario=None, t_max: int = 200):
    """The training distribution: random starts (more varied than the depot) unless a scenario
    file says otherwise; the action set always the policy's."""
    if scenario is None:
        return ScenarioConfig(grid_size=grid, obstacle_density=density, n_uavs=n_uavs,
                              action_set=action_set, t_max=t_max,
                              start_mode="random" if n_uavs == 1 else "depot")
    if isinstance(scenario, tuple):   # a mix of map families
        return tuple(training_source(action_set, grid, density, n_uavs, s, t_max) for s in scenario)
    if isinstance(scenario, FixedMap):
        return dataclasses.replace(scenario, config=scenario.config.replace(action_set=action_set))
    return scenario.replace(action_set=action_set, n_uavs=n_uavs)


def train(algo: str, source, steps: int | None = None, seed: int = 0, callback=None, stop=None,
          **overrides):
    """Train PPO or DQN on source; returns (network, history, meta for the checkpoint JSON)."""
    require("training", [seed], "seed")
    steps = steps or DEFAULT_STEPS.get(algo, 0)
    if algo == "ppo":
        cfg = PPOConfig(total_steps=steps, seed=seed, **overrides)
        net, hist = train_ppo(source, cfg, callback, stop)
    elif algo == "dqn":
        cfg = DQNConfig(total_steps=steps, seed=seed, **overrides)
        net, hist = train_dqn(source, cfg, callback, stop)
    else:
        raise ValueError(f"algo: must be 'ppo' or 'dqn', got {algo!r}")
    mix = source if isinstance(source, tuple) else (source,)
    c = mix[0].config if isinstance(mix[0], FixedMap) else mix[0]
    meta = {"algo": algo, "action_set": c.action_set, **ObservationSpec(cfg.obs_mode, cfg.obs_radius).to_meta(),
            "hidden": list(cfg.hidden), "activation": cfg.activation, "seed": seed,
            "steps": hist[-1]["steps"] if hist else 0, "wall_s": hist[-1]["wall_s"] if hist else 0.0,
            "grid_size": c.grid_size, "obstacle_density": c.obstacle_density, "n_uavs": c.n_uavs,
            "t_max": c.t_max, "scenario": c.to_dict(), **_families(mix), "hyperparameters": cfg.to_dict(),
            "reward": _weights_dict(), "torch": torch.__version__, "python": platform.python_version()}
    if algo == "ppo" and net.critic[0].in_features != meta["obs_dim"]:   # a team critic (MAPPO)
        meta["critic_dim"] = net.critic[0].in_features
    return net, hist, meta


def _families(mix: tuple) -> dict:
    """A mix of configs: every one of them in the checkpoint's JSON (map families first)."""
    if len(mix) == 1:
        return {}
    return {"families": [getattr(s, "map_family", "fixed") for s in mix],
            "scenarios": [(s.config if isinstance(s, FixedMap) else s).to_dict() for s in mix]}


def _weights_dict() -> dict:
    from dataclasses import asdict

    from .envs import TRAIN_WEIGHTS, W_CONFLICT
    return {**asdict(TRAIN_WEIGHTS), "w_conflict": W_CONFLICT}


def write_csv(history: list, path) -> pathlib.Path:
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = list(dict.fromkeys(k for row in history for k in row))
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(history)
    return path


def read_csv(path) -> list:
    with pathlib.Path(path).open() as f:
        return [{k: float(v) for k, v in row.items() if v != ""} for row in csv.DictReader(f)]

"""PettingZoo ParallelEnv face: several UAVs on one map (B = 1 BatchWorld).

Agents "uav_0".."uav_{N-1}"; UAV i flies to the goal of task i mod n_tasks (radius 0). An
agent leaves `agents` when it terminates (reached, terminal crash, out of energy, dropped
out) or is truncated (T_max). Observations (obs_mode, obs_radius) and rewards as in the
Gymnasium face; the PettingZoo module is sim_world.uav_crowd_v1 (parallel_env(); local by default).
"""
from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
from pettingzoo import ParallelEnv

from .batch import BatchWorld
from .config import ScenarioConfig
from .gym_env import info_dict
from .observation import DEFAULT_MODE, ObservationSpec, observe, observer_for
from .render import rgb_array
from .reward import RewardWeights, step_reward
from .scenario import sample_episode
from .scenario_io import default_scenario


class UavCrowdParallelEnv(ParallelEnv):
    metadata = {"render_modes": ["rgb_array"], "name": "uav_crowd_v1", "render_fps": 8}

    def __init__(self, config: ScenarioConfig | None = None, action_set: int | None = None,
                 reward_weights: RewardWeights | None = None, render_mode: str | None = None,
                 obs_mode: str = DEFAULT_MODE, obs_radius: int | None = None):
        base = config if config is not None else default_scenario()
        self.config = base.replace(action_set=action_set or base.action_set)
        self.obs_spec = ObservationSpec(obs_mode, obs_radius, self.config.action_set)
        self._observer = observer_for(self.obs_spec)
        self.render_mode = render_mode
        self.weights = reward_weights or RewardWeights()
        self.possible_agents = [f"uav_{i}" for i in range(self.config.n_uavs)]
        self.agents = []
        self._seed, self._episode, self.world = self.config.seed, -1, None

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent):
        return gym.spaces.Box(-1.0, 1.0, (self.obs_spec.obs_dim,), np.float32)

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent):
        return gym.spaces.Discrete(self.config.action_set)

    def _observations(self) -> dict:
        obs = self._all_obs()
        return {a: obs[int(a[4:])] for a in self.agents}

    def _all_obs(self) -> np.ndarray:
        return observe(self.world, self.obs_spec, observer=self._observer)[0]

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._seed, self._episode = int(seed), 0
        else:
            self._episode += 1
        spec = sample_episode(self.config, self._seed, self._episode)
        self.world = BatchWorld([spec]) if self.world is None else self.world
        self.world.reset([spec])
        goals = np.array([spec.tasks[i % len(spec.tasks)].goal for i in range(spec.n_uavs)])
        self.world.set_targets(goals[None], 0.0)
        self.agents = list(self.possible_agents)
        return self._observations(), {a: {} for a in self.agents}

    def step(self, actions: dict):
        w = self.world
        acts = np.zeros((1, w.N), dtype=np.int64)
        for a, act in actions.items():
            acts[0, int(a[4:])] = int(act)
        info = w.step(acts)
        rewards = step_reward(info, self.weights)[0]
        live = self.agents
        term = {a: bool(w.arrived[0, int(a[4:])] or not w.alive[0, int(a[4:])]) for a in live}
        trunc = {a: bool(info.timeout[0]) and not term[a] for a in live}
        obs = {a: o for a, o in zip(live, self._all_obs()[[int(a[4:]) for a in live]])}
        rew = {a: float(rewards[int(a[4:])]) for a in live}
        infos = {a: info_dict(info, w, 0, int(a[4:])) for a in live}
        self.agents = [a for a in live if not (term[a] or trunc[a])]
        return obs, rew, term, trunc, infos

    def render(self):
        if self.render_mode != "rgb_array" or self.world is None:
            return None
        return rgb_array(self.world.specs[0].grid, self.world.positions[0], self.world.targets[0])

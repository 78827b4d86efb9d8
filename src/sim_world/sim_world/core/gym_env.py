"""Gymnasium face of the world: one UAV navigating to the disaster region (B = 1 BatchWorld).

Ids in sim_world.registration.ENV_IDS ("UavCrowd-Nav-v1" A8, "UavCrowd-Nav4-v1" A4 in the
local mode, the paper's o_t; "UavCrowd-NavOracle-v0", "UavCrowd-NavOracle4-v0" in the
bfs_oracle mode, which the v0 "UavCrowd-Nav" ids also keep),
registered on `import sim_world`. Observation: the obs_mode's float32 vector in [-1, 1]
(ObservationSpec(obs_mode, obs_radius).obs_dim); reward: reward.step_reward, with the
potential-based shaping on the BFS distance when reward_weights.shaping > 0 (as the
project's trainer, uav_agent.core.envs.TrainEnv, pays it; the field is one BFS per episode).
terminated: reached the region, terminal crash, out of energy or dropped out;
truncated: T_max reached first. reset(seed=s) sets the scenario seed and episode 0; a reset
without a seed moves to the next episode of the same seed.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np

from .batch import BatchWorld
from .config import ScenarioConfig
from .observation import DEFAULT_MODE, ObservationSpec, observe, observer_for
from .render import rgb_array
from .reward import RewardWeights, potential_distance, step_reward
from .scenario import sample_episode
from .scenario_io import default_scenario


def info_dict(info, world, b: int, n: int) -> dict:
    """Per-UAV step facts as plain Python values (shared by both env faces)."""
    return {"reached": bool(info.reached[b, n]), "collided": bool(info.collided[b, n]),
            "clipped": bool(info.clipped[b, n]), "entered_restricted": bool(info.entered_restricted[b, n]),
            "energy": float(world.energy[b, n]), "delivery_failed": bool(info.delivery_failed[b, n]),
            "conflict": bool(info.conflict[b, n]), "tick": int(world.tick[b])}


class UavNavEnv(gym.Env):
    """One UAV, one map per episode, goal = the disaster region (Section 5.2)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 8}

    def __init__(self, config: ScenarioConfig | None = None, action_set: int | None = None,
                 reward_weights: RewardWeights | None = None, render_mode: str | None = None,
                 obs_mode: str = DEFAULT_MODE, obs_radius: int | None = None):
        base = config if config is not None else default_scenario()
        self.config = base.replace(n_uavs=1, action_set=action_set or base.action_set)
        self.obs_spec = ObservationSpec(obs_mode, obs_radius, self.config.action_set)
        self._observer = observer_for(self.obs_spec)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.weights = reward_weights or RewardWeights()
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (self.obs_spec.obs_dim,), np.float32)
        self.action_space = gym.spaces.Discrete(self.config.action_set)
        self._seed, self._episode, self.world, self._trail = self.config.seed, -1, None, []

    def _obs(self) -> np.ndarray:
        return observe(self.world, self.obs_spec, observer=self._observer)[0, 0]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._seed, self._episode = int(seed), 0
        else:
            self._episode += 1
        spec = sample_episode(self.config, self._seed, self._episode)
        if self.world is None:
            self.world = BatchWorld([spec])
        else:
            self.world.reset([spec])
        self._trail = [self.world.positions[0, 0].copy()]
        return self._obs(), {"episode": self._episode, "resamples": spec.resamples}

    def step(self, action):
        w = self.world
        d0 = self._potential() if self.weights.shaping else None
        info = w.step(np.array([[int(action)]], dtype=np.int64))
        d1 = self._potential() if self.weights.shaping else None
        reward = float(step_reward(info, self.weights, d0, d1)[0, 0])
        self._trail.append(w.positions[0, 0].copy())
        terminated = bool(w.arrived[0, 0] or not w.alive[0, 0])
        truncated = bool(info.timeout[0]) and not terminated
        return self._obs(), reward, terminated, truncated, info_dict(info, w, 0, 0)

    def _potential(self) -> np.ndarray:
        """(1, 1) capped BFS distance of the UAV's cell to its target (the shaping's input)."""
        r, c = self.world.positions[0, 0]
        return potential_distance(self.world.distance_fields()[:, :, r, c], self.config.grid_size)

    def render(self):
        if self.render_mode != "rgb_array" or self.world is None:
            return None
        return rgb_array(self.world.specs[0].grid, self.world.positions[0], self.world.targets[0],
                         [np.array(self._trail)])


def register_envs() -> list[str]:
    """Register the Gymnasium ids (idempotent; `import sim_world` already did); returns them."""
    from ..registration import register_envs as register

    return register()

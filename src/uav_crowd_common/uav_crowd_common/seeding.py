"""The project's seeding rule: one generator per (seed, episode, component[, uav]).

Every node and the in-process runner derive their draws from it, so the order in which
messages arrive can never change a result. Pure numpy (no rclpy)."""
from __future__ import annotations

import zlib

import numpy as np


def rng_for(seed: int, episode_index: int, component: str, uav_id: int | None = None
            ) -> np.random.Generator:
    """Generator for one (seed, episode, component[, uav]) via numpy SeedSequence spawn keys."""
    key = (int(episode_index), zlib.crc32(component.encode()))
    if uav_id is not None:
        key += (int(uav_id),)
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(int(seed), spawn_key=key)))

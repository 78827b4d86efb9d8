"""Gymnasium ids of the world, registered on `import sim_world` (as `import minigrid` does).

Entry points are strings, so registering imports gymnasium only (~50 ms); the env module
loads on the first gym.make.
"""
from __future__ import annotations

# id: (action set, observation mode); the local-observation envs read a (2R+1)^2 window, R = 3.
# Nav-v1 is the paper's o_t (local); Nav-v0 meant the BFS oracle and keeps that meaning, as a
# Gymnasium id does when its successor changes; the oracle's own ids say what it is.
ENV_IDS = {"UavCrowd-Nav-v1": (8, "local"), "UavCrowd-Nav4-v1": (4, "local"),
           "UavCrowd-NavLocal-v0": (8, "local"), "UavCrowd-NavLocal4-v0": (4, "local"),
           "UavCrowd-NavOracle-v0": (8, "bfs_oracle"), "UavCrowd-NavOracle4-v0": (4, "bfs_oracle"),
           "UavCrowd-Nav-v0": (8, "bfs_oracle"), "UavCrowd-Nav4-v0": (4, "bfs_oracle")}


def register_envs() -> list[str]:
    """Register the Gymnasium ids (idempotent); returns them."""
    import gymnasium as gym

    for env_id, (action_set, mode) in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(env_id, entry_point="sim_world.core.gym_env:UavNavEnv",
                         kwargs={"action_set": action_set, "obs_mode": mode})
    return list(ENV_IDS)

"""Shared by the evaluation tests (not a test module): a scripted stand-in for the trained
policies and a tiny hand-checkable fixed map."""
import numpy as np

from sim_world.core.config import ScenarioConfig
from sim_world.core.observation import ObservationSpec
from uav_agent.core.policy import load_policy
from sim_world.core.grid_map import GridMap
from sim_world.core.scenario import FixedMap, Task, UavProfile


class GeodesicGreedy:
    """Test double of uav_agent's Policy: the first move that brings the UAV one BFS step
    closer to its local goal (entries 24-31 of the bfs_oracle observation, the geodesic
    progress), so a test's episode is hand-checkable whatever the shipped checkpoints do."""

    action_set = 8
    obs_spec = ObservationSpec("bfs_oracle", action_set=8)

    def act(self, obs):
        return np.argmax(np.asarray(obs)[:, 24:32], axis=1).astype(np.int64)


# the methods' policies replaced: the hand-written rule for the local checkpoints, as `make paper
# --quick` in a test needs no particular checkpoint
DOUBLES = {"ppo8_local": load_policy("greedy_direction"), "dqn8_local": load_policy("greedy_direction"),
           "ppo8_oracle": GeodesicGreedy()}


def corridor(starts=((0, 0),), goal=(3, 0), size=6, energy=10.0, rep=0.8, t_max=50, **cfg):
    """Open size x size map, one task (urgency 0.5, payload 0.5, value 2) at `goal`."""
    n = len(starts)
    config = ScenarioConfig(grid_size=size, n_uavs=n, n_tasks=1, obstacle_count=0, t_max=t_max,
                            action_set=8, **cfg)
    grid = GridMap.from_cells(size, region_center=goal)
    uavs = tuple(UavProfile(i, "public", 2.0, energy, rep) for i in range(n))
    return FixedMap(config, grid, np.array(starts), (Task(0, goal, 0.5, 0.5, 100, 2.0),), uavs, "corridor")

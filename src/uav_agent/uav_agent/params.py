"""The agent node's ROS parameters (the node declares from this table; --help and
docs/parameters.md print it)."""
from __future__ import annotations

from uav_agent.conversions import PLANNERS
from sim_world.core.observation import DEFAULT_MODE, MODES
from uav_agent.core.mission import LOOKAHEAD
from uav_agent.core.policy import BASELINE_NAMES, DEFAULT_POLICY, SHIPPED
from uav_crowd_common.names import MAX_UAVS
from uav_crowd_common.params import NodeParams, Param

AGENT = NodeParams("uav_agent", "agent", "One UAV of the lockstep system (node and uav_id "
                   "uav_<i>), flying its tasks with a PPO or DQN policy along the planner's route.", (
    Param("uav_index", 0, "index i of this UAV in the scenario (node and uav_id: uav_<i>)", low=0, high=MAX_UAVS - 1, read_only=True),
    Param("scenario", "", "scenario file or folder (as the world's); empty: the paper default", read_only=True),
    Param("seed", 0, "base seed of every random draw (as the world's)", low=0, high=2**31 - 1, read_only=True),
    Param("n_uavs", 5, "UAVs of the scenario (as the world's)", low=1, high=MAX_UAVS, read_only=True),
    Param("campaign", "", "the run's campaign pool options, as the world's (this UAV's declared profile)", read_only=True),
    Param("policy", DEFAULT_POLICY, "navigation policy: a checkpoint (*_local: the paper's o_t; *_oracle: the BFS oracle) or a hand-written rule", choices=SHIPPED + BASELINE_NAMES, read_only=True),
    Param("obs_mode", DEFAULT_MODE, "the observation the policy must read (local: the paper's o_t; bfs_oracle only when asked for)", choices=MODES, read_only=True),
    Param("planner", "GA_ACO", "route planner the policy follows; none: fly to the task goal", choices=PLANNERS, read_only=True),
    Param("lookahead", LOOKAHEAD["local"], "local goal = the route cell this many cells past the furthest reached", low=1, high=1000, read_only=True),
    Param("takeoff_gap", 0, "ticks between two UAVs' take-off slots (uav_agent.core.takeoff); 0: all at tick 0", low=0, high=1000, read_only=True),
    Param("takeoff_clearance", 0, "take off only with no UAV in the air within this many cells; 0: no check", low=0, high=64, read_only=True),
    Param("planner_budget_s", 5.0, "time budget of each route request", low=0.001, high=3600.0, read_only=True),
    Param("planner_timeout_s", 1.0, "wall-clock wait for a route before flying on the policy alone", low=0.01, high=30.0),
    Param("heartbeat_deadline_s", 1.0, "status QoS deadline/lease; <= the orchestrator's", low=0.01, high=600.0, read_only=True),
    Param("tick_timeout_s", 2.0, "wall-clock wait for a tick's assignments", low=0.001, high=60.0),
    Param("first_tick_timeout_s", 10.0, "the wait for registration and tick 0's assignments", low=0.001, high=600.0),
))

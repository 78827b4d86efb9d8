"""The planner node's ROS parameters (the node declares from this table; --help and
docs/parameters.md print it)."""
from __future__ import annotations

from uav_crowd_common.params import NodeParams, Param

PLANNER = NodeParams("planner_node", "planner", "Serves PlanRoute (GA, ACO, GA_ACO, A*) on the "
                     "world's current map.", (
    Param("max_time_budget_s", 2.0, "upper bound on any request's time budget (s)", low=0.001, high=60.0),
    Param("map_wait_s", 2.0, "how long a request for a newer map than the planner holds waits for it "
          "(the world's map and an agent's request travel apart)", low=0.0, high=60.0),
    Param("workers", 2, "worker processes that plan routes at once (0: plan in the node's process)",
          low=0, high=64, read_only=True),
))

"""The planner node: serves PlanRoute (GA, ACO, GA_ACO, A*) on the world's current map."""
from __future__ import annotations

import sys

from rclpy.node import Node

from uav_crowd_common import names
from uav_crowd_common.params import declare
from uav_crowd_common.runtime import run_nodes


class PlannerNode(Node):
    def __init__(self, node_name: str = names.NODE_PLANNER, **kwargs):
        super().__init__(node_name, **kwargs)
        self.max_time_budget_s = declare(self, "max_time_budget_s", 2.0, "upper bound on any request's time budget", low=0.001, high=60.0)
        self.workers = declare(self, "workers", 4, "plans computed concurrently", low=1, high=64, read_only=True)
        self.get_logger().info("planner node: GA / ACO / GA_ACO / A* route refinement service")


def main(args=None) -> None:
    sys.exit(run_nodes([PlannerNode], args=args))

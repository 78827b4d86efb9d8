"""A UAV agent node: one UAV flying its assigned tasks with a PPO or DQN policy."""
from __future__ import annotations

import sys

from rclpy.node import Node

from uav_crowd_common import names
from uav_crowd_common.params import declare
from uav_crowd_common.runtime import run_nodes


class AgentNode(Node):
    def __init__(self, node_name: str = "uav_0", **kwargs):
        super().__init__(node_name, **kwargs)
        self.uav_index = declare(self, "uav_index", 0, "index of this UAV in the scenario", low=0, high=199, read_only=True)
        self.policy = declare(self, "policy", "dqn8", "navigation policy checkpoint", choices=("ppo4", "ppo8", "dqn4", "dqn8"), read_only=True)
        self.planner_timeout_s = declare(self, "planner_timeout_s", 0.5, "wait for a route before flying on the policy alone", low=0.01, high=30.0)
        self.get_logger().info(f"UAV agent {self.uav_index}: {self.policy} navigation policy")


def main(args=None) -> None:
    sys.exit(run_nodes([AgentNode], args=args))

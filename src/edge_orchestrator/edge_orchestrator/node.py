"""The edge orchestrator node: task pool, registry, dispatch, incentives and fairness."""
from __future__ import annotations

import sys

from rclpy.node import Node

from uav_crowd_common import names
from uav_crowd_common.params import declare
from uav_crowd_common.runtime import run_nodes


class OrchestratorNode(Node):
    def __init__(self, node_name: str = names.NODE_ORCHESTRATOR, **kwargs):
        super().__init__(node_name, **kwargs)
        self.mode = declare(self, "mode", "proposed", "dispatch mode", choices=("proposed", "centralized"), read_only=True)
        self.heartbeat_deadline_s = declare(self, "heartbeat_deadline_s", 1.0, "silence after which a UAV is dropped", low=0.01, high=600.0)
        self.get_logger().info(f"orchestrator node: task pool, reliability-aware dispatch, incentives (mode {self.mode})")


def main(args=None) -> None:
    sys.exit(run_nodes([OrchestratorNode], args=args))

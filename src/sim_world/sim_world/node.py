"""The world node: owns simulated time, the map and the episodes (thin layer over sim_world.core)."""
from __future__ import annotations

import sys

from rclpy.node import Node

from uav_crowd_common import names
from uav_crowd_common.graph import missing_peers
from uav_crowd_common.params import declare
from uav_crowd_common.runtime import run_nodes


class WorldNode(Node):
    def __init__(self, node_name: str = names.NODE_WORLD, **kwargs):
        super().__init__(node_name, **kwargs)
        self.scenario = declare(self, "scenario", "", "scenario file or folder; empty: the embedded paper default", read_only=True)
        self.seed = declare(self, "seed", 0, "base seed of every random draw", low=0, high=2**31 - 1, read_only=True)
        self.episodes = declare(self, "episodes", 1, "episodes to run before the node finishes", low=1, high=1_000_000)
        self.n_uavs = declare(self, "n_uavs", 5, "UAV agents taking part", low=0, high=200, read_only=True)
        self.tick_timeout_s = declare(self, "tick_timeout_s", 2.0, "wait for actions before a tick counts them lost", low=0.001, high=60.0)
        self.discovery_timeout_s = declare(self, "discovery_timeout_s", 20.0, "time allowed for every peer to appear in the graph", low=0.1, high=600.0)
        self.exit_after_discovery = declare(self, "exit_after_discovery", False, "finish once every peer is discovered (graph check)")
        self.exit_code = 0
        self._expected = [names.NODE_ORCHESTRATOR, names.NODE_PLANNER] + [
            f"{names.NODE_AGENT_PREFIX}{i}" for i in range(self.n_uavs)]
        self._waited = 0.0
        self.get_logger().info(
            f"world node: simulator of the crowdsourced multi-UAV grid world "
            f"({self.n_uavs} UAVs, seed {self.seed}, scenario {self.scenario or 'paper default'})")
        self._discovery_timer = self.create_timer(0.1, self._check_discovery)

    def _check_discovery(self) -> None:
        self._waited += 0.1
        missing = missing_peers(self, self._expected)
        if not missing:
            self._discovery_timer.cancel()
            self.get_logger().info(f"discovered all {len(self._expected)} peers: {', '.join(self._expected)}")
            if self.exit_after_discovery:
                self._finish(0)
        elif self._waited >= self.discovery_timeout_s:
            self._discovery_timer.cancel()
            self.get_logger().error(f"peers not discovered after {self.discovery_timeout_s} s: {', '.join(missing)}")
            self._finish(3)

    def _finish(self, code: int) -> None:
        self.exit_code = code
        self.context.try_shutdown()


def main(args=None) -> None:
    sys.exit(run_nodes([WorldNode], args=args))

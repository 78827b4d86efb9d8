"""The viz node: the run in standard ROS types, for Foxglove and RViz (no setup needed).

An observer: it subscribes to the system's topics (sim_world.viz.feed.INPUTS), publishes
  /viz/map            nav_msgs/OccupancyGrid (obstacles 100, free 0, zones 70 hard / 40 penalty;
                      frame `map`, 1 cell = 1 m; transient local), per episode
  /viz/uavs           visualization_msgs/MarkerArray: UAVs (colour by owner kind and state),
                      labels (id, energy, rep), trails; per tick
  /viz/tasks          visualization_msgs/MarkerArray: the disaster region and the tasks
                      (colour by task state); when the task pool changes
  /viz/route/<uav>    nav_msgs/Path: the UAV's current planner route (transient local)
and never anything the lockstep reads. The views of a tick carry the WorldTick's stamp (the
task views the TaskArray's). On a loaded machine `niceness` lets the views wait, not the ticks.
Every message is in the fixed frame `map` (RViz's default fixed frame; the shipped Foxglove
layout follows it), so no /tf is needed.
With `live` = [HOST:]PORT it also serves every topic of the graph to Foxglove (viz.live).
Owner kinds are not on any topic: like an agent, the node derives episode k itself
(sample_episode with the run's scenario and seed) when the map of k arrives.
"""
from __future__ import annotations

import os
import sys

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from sim_world.core.campaign import EpisodeSource
from sim_world.core.scenario_io import resolve_scenarios
from sim_world.params import VIZ
from sim_world.recording.recorder import import_message_type
from uav_crowd_common import names, qos
from uav_crowd_common.params import declare_all
from uav_crowd_common.runtime import run_nodes

from . import messages, standard
from .feed import INPUTS, MAP, TASKS, UAVS, feed
from .scene import Scene

# Views: reliable, a few kept (a viewer that falls behind skips, the run does not wait).
VIEW = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.VOLATILE)
# Inputs: reliable, volatile, no deadline: compatible with every publisher of the system.
INPUT = QoSProfile(depth=qos.FLEET_DEPTH, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)
LATCHED_INPUTS = {names.WORLD_MAP: qos.MAP_IN, names.ORCH_PAYMENTS: qos.EPISODE_RESULTS_IN,
                  names.ORCH_METRICS: qos.EPISODE_RESULTS_IN}


class VizNode(Node):
    def __init__(self, node_name: str = names.NODE_VIZ, **kwargs):
        super().__init__(node_name, **kwargs)
        v = declare_all(self, VIZ)
        scenario, self.seed, n_uavs, live, self.niceness = (v[k] for k in ("scenario", "seed", "n_uavs", "live", "niceness"))
        self.source = EpisodeSource(resolve_scenarios(scenario or None, n_uavs=n_uavs), self.seed, v["campaign"])
        self.scene = Scene()
        self.pub_map = self.create_publisher(messages.OccupancyGrid, names.VIZ_MAP, qos.MAP,
                                            event_callbacks=qos.QUIET_PUB)
        self.pub_uavs = self.create_publisher(messages.MarkerArray, names.VIZ_UAVS, VIEW, event_callbacks=qos.QUIET_PUB)
        self.pub_tasks = self.create_publisher(messages.MarkerArray, names.VIZ_TASKS, VIEW, event_callbacks=qos.QUIET_PUB)
        # One route topic per UAV from the start, so a recorder has them all before tick 0.
        self.pub_routes = {uav_id: self.create_publisher(messages.Path, names.VIZ_ROUTE_PREFIX + uav_id, qos.MAP,
                                                           event_callbacks=qos.QUIET_PUB)
                           for uav_id in (names.agent_name(i) for i in range(n_uavs))}
        for topic, type_name in INPUTS.items():
            self.create_subscription(import_message_type(type_name), topic,
                                     lambda msg, topic=topic: self._on_input(topic, msg),
                                     LATCHED_INPUTS.get(topic, INPUT), event_callbacks=qos.QUIET_SUB)
        self.live = None
        if live:
            from .live import LiveServer

            self.live = LiveServer(self, live)   # raises ValueError (exit 2) on a bad or busy address
            self.get_logger().info(f"Foxglove WebSocket server on ws://{self.live.address} "
                                   f"(Open connection -> Foxglove WebSocket)")
        self.get_logger().info(f"viz node: {names.VIZ_MAP}, {names.VIZ_UAVS}, {names.VIZ_TASKS}, "
                               f"{names.VIZ_ROUTE_PREFIX}<uav> in frame '{names.VIZ_FRAME}'")

    def _on_input(self, topic: str, msg) -> None:
        if self.niceness and topic == names.WORLD_TICK:
            os.nice(self.niceness)
            self.niceness = 0
        changed = feed(self.scene, topic, msg)
        if not changed:
            return
        # a view of a tick (or task pool) carries its stamp: viewers and tests match them up
        stamp = getattr(msg, "stamp", None)
        if stamp is None or (stamp.sec == 0 and stamp.nanosec == 0):
            stamp = self.get_clock().now().to_msg()
        if MAP in changed:
            self._owner_kinds(self.scene.episode)
            self.pub_map.publish(messages.occupancy_grid(self.scene.grid, stamp))
        if UAVS in changed:
            self.pub_uavs.publish(messages.marker_array(standard.uav_marks(self.scene), stamp))
        if TASKS in changed:
            self.pub_tasks.publish(messages.marker_array(standard.task_marks(self.scene), stamp))
        routes = standard.route_points(self.scene)
        for uav_id in changed & set(routes):
            if uav_id in self.pub_routes:
                self.pub_routes[uav_id].publish(messages.path(routes[uav_id], stamp))

    def _owner_kinds(self, episode: int) -> None:
        spec = self.source.episode(episode)
        self.scene.set_owner_kinds({f"{names.NODE_AGENT_PREFIX}{i}": u.owner_kind
                                    for i, u in enumerate(spec.uavs)})

    def close(self) -> None:
        if self.live is not None:
            self.live.close()
            self.live = None


def main(args=None) -> None:
    sys.exit(run_nodes([VizNode], args=args))

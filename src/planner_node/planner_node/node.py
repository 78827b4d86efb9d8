"""The planner node: serves PlanRoute (GA, ACO, GA_ACO, A*) on the world's current map.

The map comes from the world's map topic (transient local). A request names the map
version it was made for; one made for a newer version than the planner holds waits up to
map_wait_s for that map, and one for another version is refused with the reason.
Requests run on a reentrant callback group of a multi-threaded executor, so a long plan
does not hold up the others, and are planned in worker processes (planner_node.workers), so
a burst of them uses every core.
"""
from __future__ import annotations

import sys
import threading
import time

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.task import Future

from uav_crowd_msgs.msg import GridMap as GridMapMsg
from uav_crowd_msgs.srv import PlanRoute

from planner_node.conversions import (ALGORITHM_NAMES, fill_response, request_arguments,
                                      weights_from_request)
from planner_node.workers import PlanWorkers
from sim_world.conversions import grid_map_from_msg
from uav_crowd_common import names, qos
from planner_node.params import PLANNER
from uav_crowd_common.params import declare_all
from uav_crowd_common.runtime import run_nodes
from uav_crowd_common.secure_node import SecureNode


class PlannerNode(Node):
    executor_threads = 4   # plans served concurrently (run_nodes)

    def __init__(self, node_name: str = names.NODE_PLANNER, **kwargs):
        super().__init__(node_name, **kwargs)
        v = declare_all(self, PLANNER)
        self.workers = PlanWorkers(v["workers"], self.get_logger().error)   # a burst of routes on every core
        self._lock = threading.Lock()
        self._map = None
        self._action_set = 8
        self._map_waits: list = []   # (version, Future, deadline) of requests for a newer map
        self.requests_served = 0
        self.secure = SecureNode(self, owned=(names.SRV_PLAN_ROUTE,))
        self.create_subscription(GridMapMsg, names.WORLD_MAP, self._on_map, qos.MAP_IN,
                                 callback_group=MutuallyExclusiveCallbackGroup())
        qos.introspect(self, self.create_service(PlanRoute, names.SRV_PLAN_ROUTE, self._on_plan,
                                                 qos_profile=qos.SERVICE,
                                                 callback_group=ReentrantCallbackGroup()))
        self._wait_timer = self.create_timer(0.05, self._expire_map_waits,
                                             callback_group=MutuallyExclusiveCallbackGroup())
        self._wait_timer.cancel()   # runs only while a request waits
        self.get_logger().info("planner node: GA / ACO / GA_ACO / A* route refinement service "
                               f"on {names.SRV_PLAN_ROUTE}")

    def _on_map(self, msg: GridMapMsg) -> None:
        if not self.secure.admit(names.WORLD_MAP, msg):
            return
        try:
            grid_map = grid_map_from_msg(msg)
        except ValueError as err:
            self.get_logger().error(f"ignoring a bad map message: {err}")
            return
        with self._lock:
            self._map, self._action_set = grid_map, int(msg.action_set) or 8
            came = [f for v, f, _ in self._map_waits if v <= grid_map.version]
            self._map_waits = [w for w in self._map_waits if w[0] > grid_map.version]
            if not self._map_waits:
                self._wait_timer.cancel()
        for fut in came:
            fut.set_result(None)
        self.get_logger().info(f"map version {grid_map.version}: {grid_map.size}x{grid_map.size}, "
                               f"{int(grid_map.obstacles.sum())} obstacles")

    async def _on_plan(self, req: PlanRoute.Request, res: PlanRoute.Response) -> PlanRoute.Response:
        why = self.secure.request_refused(names.SRV_PLAN_ROUTE, req)
        if why:
            res.success, res.message = False, why
            return self.secure.seal_reply(names.SRV_PLAN_ROUTE, res, req)
        await self._map_wait(int(req.map_version))   # still not here: _plan says which it holds
        try:
            return self.secure.seal_reply(names.SRV_PLAN_ROUTE, self._plan(req, res), req)
        except Exception as exc:  # a bad request must never take the service down
            self.get_logger().error(f"PlanRoute failed: {type(exc).__name__}: {exc}")
            res.success, res.message = False, f"internal error: {type(exc).__name__}: {exc}"
            return self.secure.seal_reply(names.SRV_PLAN_ROUTE, res, req)

    async def _map_wait(self, version: int) -> None:
        """Until the planner holds map `version` or a later one, at most map_wait_s: the agent
        asks as soon as its own copy of a new map has come, the planner's may come later."""
        with self._lock:
            wait_s = self.get_parameter("map_wait_s").value
            if (self._map is not None and version <= self._map.version) or wait_s <= 0:
                return
            fut = Future()
            self._map_waits.append((version, fut, time.monotonic() + wait_s))
            self._wait_timer.reset()
        await fut

    def _expire_map_waits(self) -> None:
        now = time.monotonic()
        with self._lock:
            gone = [f for _, f, deadline in self._map_waits if deadline <= now]
            self._map_waits = [w for w in self._map_waits if w[2] > now]
            if not self._map_waits:
                self._wait_timer.cancel()
        for fut in gone:
            fut.set_result(None)

    def _plan(self, req: PlanRoute.Request, res: PlanRoute.Response) -> PlanRoute.Response:
        with self._lock:
            grid_map, action_set = self._map, self._action_set
            self.requests_served += 1
        if grid_map is None:
            res.success, res.message = False, "no map received yet on " + names.WORLD_MAP
            return res
        if req.map_version != grid_map.version:
            res.success = False
            res.message = (f"request made for map version {req.map_version}, "
                           f"but the planner holds version {grid_map.version}")
            return res
        if req.algorithm not in ALGORITHM_NAMES:
            allowed = ", ".join(f"{code} ({name})" for code, name in ALGORITHM_NAMES.items())
            res.success = False
            res.message = f"unknown algorithm code {req.algorithm}; allowed: {allowed}"
            return res
        try:
            weights = weights_from_request(req)
        except ValueError as err:
            res.success, res.message = False, f"bad cost weights: {err}"
            return res
        args = request_arguments(req)
        # read per request: a later set_parameters takes effect at once (NaN stays NaN: refused)
        cap = self.get_parameter("max_time_budget_s").value
        args["time_budget_s"] = min(args["time_budget_s"], cap)
        result = self.workers.plan(grid_map, weights=weights, action_set=action_set, **args)
        return fill_response(res, result)

    def destroy_node(self):
        self.workers.close()
        return super().destroy_node()




def main(args=None) -> None:
    sys.exit(run_nodes([PlannerNode], args=args, threads=PlannerNode.executor_threads))

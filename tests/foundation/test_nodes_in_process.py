"""All four nodes on one executor in this process: messages, the PlanRoute service, parameters."""
from __future__ import annotations

import math

import numpy as np
import pytest
import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter

import uav_crowd_msgs.msg as msgs
from uav_crowd_msgs.srv import PlanRoute

from edge_orchestrator.node import OrchestratorNode
from planner_node.node import PlannerNode
from sim_world.conversions import grid_map_to_msg
from sim_world.core.grid_map import GridMap
from sim_world.node import WorldNode
from uav_agent.node import AgentNode
from uav_crowd_common import names, qos

MESSAGE_TYPES = [getattr(msgs, n) for n in dir(msgs)
                 if isinstance(getattr(msgs, n), type) and hasattr(getattr(msgs, n), "get_fields_and_field_types")]


@pytest.fixture
def system(ros_context):
    """world, orchestrator, planner and one agent on one executor, plus a test client node."""
    nodes = [WorldNode(context=ros_context), OrchestratorNode(context=ros_context),
             PlannerNode(context=ros_context), AgentNode(context=ros_context)]
    probe = rclpy.create_node("probe", context=ros_context)
    executor = MultiThreadedExecutor(num_threads=4, context=ros_context)
    for node in [*nodes, probe]:
        executor.add_node(node)
    yield executor, nodes, probe
    for node in [*nodes, probe]:
        executor.remove_node(node)
        node.destroy_node()
    executor.shutdown()


def _filled(msg_type, depth=0):
    """An instance with every field set to a distinctive non-default value."""
    msg = msg_type()
    for i, (field, kind) in enumerate(msg_type.get_fields_and_field_types().items()):
        seed = 3 + i + 7 * depth
        if kind == "string":
            value = f"{field}-{seed}"
        elif kind == "boolean":
            value = True
        elif kind in ("float", "double"):
            value = seed + 0.25
        elif kind.startswith(("int", "uint", "octet", "byte")):
            value = seed
        elif kind.startswith("sequence<float"):
            value = [0.5, 1.5, float(seed)]
        elif kind.startswith("sequence<string"):
            value = [f"{field}-{seed}", "b"]
        elif kind.startswith(("sequence<int", "sequence<uint")):
            value = [seed, seed + 1]
        elif kind.startswith("sequence<"):
            inner = kind[len("sequence<"):-1]
            value = [_filled(_resolve(inner), depth + 1) for _ in range(2)]
        else:
            value = _filled(_resolve(kind), depth + 1)
        setattr(msg, field, value)
    return msg


def _resolve(kind: str):
    package, _, name = kind.partition("/msg/") if "/msg/" in kind else kind.partition("/")
    module = __import__(f"{package}.msg", fromlist=[name])
    return getattr(module, name)


def test_every_message_type_round_trips_intact(system, spin_until):
    executor, _nodes, probe = system
    assert len(MESSAGE_TYPES) >= 15
    received = {}
    for t in MESSAGE_TYPES:
        probe.create_subscription(t, f"/test/{t.__name__}",
                                  lambda m, n=t.__name__: received.setdefault(n, m), qos.LOCKSTEP)
    publishers = {t: probe.create_publisher(t, f"/test/{t.__name__}", qos.LOCKSTEP) for t in MESSAGE_TYPES}
    sent = {t.__name__: _filled(t) for t in MESSAGE_TYPES}

    def publish_all():
        for t, pub in publishers.items():
            if t.__name__ not in received:
                pub.publish(sent[t.__name__])
        return len(received) == len(MESSAGE_TYPES)

    assert spin_until(executor, publish_all, timeout_s=10.0), \
        f"not received: {sorted(set(sent) - set(received))}"
    for name, msg in sent.items():
        assert received[name] == msg, name


def _map(version=7):
    obstacles = np.zeros((8, 8), dtype=bool)
    obstacles[3, 0:6] = True
    return GridMap(size=8, obstacles=obstacles, region_center=(6, 1), version=version)


def _call(executor, spin_until, client, req):
    assert spin_until(executor, lambda: client.service_is_ready(), timeout_s=10.0)
    future = client.call_async(req)
    assert spin_until(executor, future.done, timeout_s=10.0)
    return future.result()


def test_plan_route_answered_on_the_published_map(system, spin_until):
    executor, nodes, probe = system
    planner = nodes[2]
    map_pub = probe.create_publisher(msgs.GridMap, names.WORLD_MAP, qos.MAP)
    map_pub.publish(grid_map_to_msg(_map(), action_set=8))
    assert spin_until(executor, lambda: planner._map is not None, timeout_s=10.0)
    client = probe.create_client(PlanRoute, names.SRV_PLAN_ROUTE)

    req = PlanRoute.Request(map_version=7, start=msgs.Cell(x=0, y=1), goal=msgs.Cell(x=6, y=1),
                            algorithm=PlanRoute.Request.ALGO_ASTAR, time_budget_s=1.0, seed=1)
    res = _call(executor, spin_until, client, req)
    assert res.success, res.message
    path = [(c.x, c.y) for c in res.waypoints]
    assert path[0] == (0, 1) and path[-1] == (6, 1)
    assert all(not _map().obstacles[x, y] for x, y in path)
    assert res.proven_optimal and math.isfinite(res.cost_j) and res.length == len(path) - 1

    req.algorithm = PlanRoute.Request.ALGO_GA_ACO
    hybrid = _call(executor, spin_until, client, req)
    assert hybrid.success and hybrid.cost_j >= res.cost_j - 1e-9

    req.map_version = 6
    stale = _call(executor, spin_until, client, req)
    assert not stale.success and "version 6" in stale.message and "version 7" in stale.message

    req.map_version, req.goal = 7, msgs.Cell(x=3, y=2)  # inside an obstacle
    blocked = _call(executor, spin_until, client, req)
    assert not blocked.success and "goal" in blocked.message and "obstacle" in blocked.message


def test_parameter_outside_its_range_is_refused_with_a_reason(system):
    _executor, nodes, _probe = system
    world, _orch, planner, agent = nodes
    result = planner.set_parameters([Parameter("max_time_budget_s", value=1000.0)])[0]
    assert not result.successful and result.reason
    assert planner.get_parameter("max_time_budget_s").value == 2.0
    ok = planner.set_parameters([Parameter("max_time_budget_s", value=0.5)])[0]
    assert ok.successful and planner.get_parameter("max_time_budget_s").value == 0.5
    read_only = world.set_parameters([Parameter("seed", value=5)])[0]
    assert not read_only.successful and "read-only" in read_only.reason
    bad_choice = agent.set_parameters([Parameter("planner_timeout_s", value=-1.0)])[0]
    assert not bad_choice.successful and bad_choice.reason


def test_out_of_range_parameter_at_start_is_refused(ros_context):
    with pytest.raises(rclpy.exceptions.InvalidParameterValueException) as err:
        WorldNode(context=ros_context, parameter_overrides=[Parameter("n_uavs", value=500)])
    assert "n_uavs" in str(err.value)


def test_wait_sets_do_not_grow_with_the_fleet(ros_context):
    """Each QoS-event handler is a Python waitable that every wake-up of the node's executor
    walks (and checks against the others): no node has one per UAV. Beyond rclpy's own (the
    /parameter_events publisher of every node) only the latched map subscriptions keep the
    incompatible-QoS warnings, and the orchestrator its on /uav/status."""
    from sim_world.viz.node import VizNode

    def waitables(n: int) -> dict:
        made = [WorldNode(context=ros_context, parameter_overrides=[Parameter("n_uavs", value=n)]),
                OrchestratorNode(context=ros_context),
                VizNode(context=ros_context, parameter_overrides=[Parameter("n_uavs", value=n)]),
                PlannerNode(context=ros_context), AgentNode(context=ros_context)]
        try:
            assert len(list(made[2].publishers)) > n   # the viz has a route publisher per UAV
            return {node.get_name(): len(list(node.waitables)) for node in made}
        finally:
            for node in made:
                node.destroy_node()

    bare = rclpy.create_node("bare", context=ros_context)
    own = len(list(bare.waitables))
    bare.destroy_node()
    few, many = waitables(3), waitables(40)
    assert few == many
    assert many["world"] == many["viz"] == own, many
    assert many["planner"] == many["uav_0"] == own + 2, many     # the map subscription's two
    assert many["orchestrator"] == own + 2 + 2, many             # + /uav/status's two

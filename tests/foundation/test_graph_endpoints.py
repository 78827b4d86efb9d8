"""The world's wait for the lockstep endpoints (uav_crowd_common.graph.missing_endpoints)
with real participants: agents that share one reader of the fleet-wide topics in a container
count as read, in any layout, and what is missing is said."""
from __future__ import annotations

import time

import pytest
import rclpy

from uav_crowd_common import graph, names, qos
from uav_crowd_msgs.msg import AssignmentArray, TaskOutcome, UavAction, UavStatus, WorldTick

AGENT_PUBLISHES = ((UavStatus, names.UAV_STATUS), (TaskOutcome, names.UAV_OUTCOME), (UavAction, names.UAV_ACTION))
FLEET_WIDE = ((WorldTick, names.WORLD_TICK), (AssignmentArray, names.ORCH_ASSIGNMENTS))


class Participants:
    """context() -> an rclpy Context of its own (a DDS participant, as another process has);
    node(...) -> a node there with these endpoints, kept until the test ends."""

    def __init__(self, domain_id):
        self.domain_id, self.contexts, self.nodes = domain_id, [], []

    def context(self):
        self.contexts.append(rclpy.Context())
        rclpy.init(context=self.contexts[-1], domain_id=self.domain_id)
        return self.contexts[-1]

    def node(self, name, context, publishes=(), reads=()):
        node = rclpy.create_node(name, context=context)
        for msg_type, topic in publishes:
            node.create_publisher(msg_type, topic, qos.LOCKSTEP)
        for msg_type, topic in reads:
            node.create_subscription(msg_type, topic, lambda _m: None, qos.LOCKSTEP)
        self.nodes.append(node)
        return node

    def close(self):
        for node in self.nodes:
            node.destroy_node()
        for c in self.contexts:
            c.try_shutdown()


@pytest.fixture
def rig():
    from conftest import TEST_DOMAIN_ID

    r = Participants(TEST_DOMAIN_ID)
    yield r
    r.close()


def _settles(predicate, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while not predicate() and time.monotonic() < deadline:
        time.sleep(0.05)
    return predicate()


def test_a_containers_one_reader_counts_for_its_agents_and_a_reader_missing_elsewhere_is_named(rig):
    world = rig.node("world", rig.context(), publishes=[(WorldTick, names.WORLD_TICK)],
                     reads=[(AssignmentArray, names.ORCH_ASSIGNMENTS)])
    orch = rig.node("orchestrator", rig.context(), publishes=[(AssignmentArray, names.ORCH_ASSIGNMENTS)],
                    reads=AGENT_PUBLISHES)
    container = rig.context()   # uav_0 and uav_1 in one process: uav_0 holds the readers of both
    rig.node("uav_0", container, publishes=AGENT_PUBLISHES, reads=FLEET_WIDE)
    rig.node("uav_1", container, publishes=AGENT_PUBLISHES)
    rig.node("viz", rig.context(), reads=FLEET_WIDE)   # an observer: its readers stand in for nobody
    assert _settles(lambda: graph.missing_endpoints(world, 3) == [
        f"{topic} (2/3 publishers, 1/1 subscribers)" for _type, topic in AGENT_PUBLISHES
    ] + [f"{names.WORLD_TICK} (1/1 publishers; subscribers: orchestrator's missing, 1/1 agent participants)"])

    uav_2 = rig.node("uav_2", rig.context(), publishes=AGENT_PUBLISHES)   # a process of its own, no readers yet
    assert _settles(lambda: graph.missing_endpoints(world, 3) == [
        f"{names.WORLD_TICK} (1/1 publishers; subscribers: orchestrator's missing, 1/2 agent participants "
        "(none for uav_2))",
        f"{names.ORCH_ASSIGNMENTS} (1/1 publishers; subscribers: world's in, 1/2 agent participants (none for uav_2))"])

    for msg_type, topic in FLEET_WIDE:
        uav_2.create_subscription(msg_type, topic, lambda _m: None, qos.LOCKSTEP)
    assert _settles(lambda: graph.missing_endpoints(world, 3) == [
        f"{names.WORLD_TICK} (1/1 publishers; subscribers: orchestrator's missing, 2/2 agent participants)"])
    orch.create_subscription(WorldTick, names.WORLD_TICK, lambda _m: None, qos.LOCKSTEP)
    assert _settles(lambda: graph.missing_endpoints(world, 3) == [])


def test_an_agent_whose_container_holds_no_reader_is_waited_for(rig):
    """Two agents in one process, neither holding a reader: the other process's reader of
    uav_0 does not count for them."""
    world = rig.node("world", rig.context(), publishes=[(WorldTick, names.WORLD_TICK)],
                     reads=[(AssignmentArray, names.ORCH_ASSIGNMENTS)])
    rig.node("orchestrator", rig.context(), publishes=[(AssignmentArray, names.ORCH_ASSIGNMENTS)],
             reads=[*AGENT_PUBLISHES, (WorldTick, names.WORLD_TICK)])
    rig.node("uav_0", rig.context(), publishes=AGENT_PUBLISHES, reads=FLEET_WIDE)
    container = rig.context()
    for name in ("uav_1", "uav_2"):
        rig.node(name, container, publishes=AGENT_PUBLISHES)
    assert _settles(lambda: graph.missing_endpoints(world, 3) == [
        f"{topic} (1/1 publishers; subscribers: {peer}'s in, 1/2 agent participants (none for uav_1, uav_2))"
        for topic, peer in ((names.WORLD_TICK, "orchestrator"), (names.ORCH_ASSIGNMENTS, "world"))])

"""A flood from a participant without a key displaces no authentic sample (qos.inbox).

DDS keeps one keep-last queue per reader for all of a topic's writers: while the node is busy,
whatever a rogue publishes replaces the authentic samples it has not taken yet, before any seal
is checked. tests/system/test_rogue.py met it as the planner losing an episode's map to the
rogue's forged maps (its routes then refused). Each case stalls a reader on its first sample,
sends one authentic sample and then depth + 5 forged ones, and looks at what the reader got:
through qos.inbox, everything; through the bare keep-last profile (the control), not the
authentic one."""
from __future__ import annotations

import threading
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor

from uav_crowd_common import qos
from uav_crowd_msgs.msg import UavAction

STALL_S = 0.5


def _received(context, topic: str, reader_profile, writer_profile) -> list:
    """uav_ids of every sample a reader on `reader_profile` takes, its first callback stalled."""
    reader = rclpy.create_node("flood_reader", context=context)
    writers = [rclpy.create_node(name, context=context) for name in ("flood_world", "flood_rogue")]
    got, stalled = [], threading.Event()

    def on_sample(msg):
        if not stalled.is_set():
            stalled.set()
            time.sleep(STALL_S)   # the node busy elsewhere
        got.append(msg.uav_id)

    reader.create_subscription(UavAction, topic, on_sample, reader_profile)
    world, rogue = (w.create_publisher(UavAction, topic, writer_profile) for w in writers)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(reader)
    spinning = threading.Thread(target=executor.spin, daemon=True)
    spinning.start()
    try:
        deadline = time.monotonic() + 10.0
        while min(world.get_subscription_count(), rogue.get_subscription_count()) < 1:
            assert time.monotonic() < deadline, "the reader was not matched"
            time.sleep(0.01)
        time.sleep(0.2)
        world.publish(UavAction(uav_id="first"))   # sets the stall off
        assert _wait(stalled.is_set), "no sample reached the reader"
        world.publish(UavAction(uav_id="authentic"))
        for _ in range(writer_profile.depth + 5):
            rogue.publish(UavAction(uav_id="forged"))
        n = writer_profile.depth + 7
        _wait(lambda: len(got) >= n, timeout_s=STALL_S + 5.0)
        time.sleep(0.2)   # nothing more is coming
        return list(got)
    finally:
        executor.shutdown()
        for node in (reader, *writers):
            node.destroy_node()


def _wait(predicate, timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not predicate() and time.monotonic() < deadline:
        time.sleep(0.005)
    return predicate()


@pytest.mark.parametrize("name", ["MAP", "LOCKSTEP"])
def test_a_flood_while_the_reader_is_busy_replaces_no_authentic_sample(ros_context, name):
    profile = getattr(qos, name)
    got = _received(ros_context, f"/flood_test/{name.lower()}", qos.inbox(profile), profile)
    assert got[:2] == ["first", "authentic"], got[:5]
    assert got.count("forged") == profile.depth + 5
    control = _received(ros_context, f"/flood_test/{name.lower()}_bare", profile, profile)
    assert control[0] == "first" and "authentic" not in control, control[:5]


def test_every_reader_of_a_sealed_topic_keeps_all_and_every_writer_keeps_last(ros_context):
    """The nodes' own endpoints: a reader of any topic the security policy covers takes a
    keep-all profile (the viz's per-tick views aside: a live view should skip, not lag);
    writers keep last (a keep-all writer waits on every reader's acknowledgement)."""
    from rclpy.parameter import Parameter
    from rclpy.qos import HistoryPolicy

    from edge_orchestrator.node import OrchestratorNode
    from planner_node.node import PlannerNode
    from sim_world.node import WorldNode
    from uav_agent.node import AgentNode
    from uav_crowd_common.security.policy import default_policy

    sealed = set(default_policy().rules)
    made = [WorldNode(context=ros_context, parameter_overrides=[Parameter("n_uavs", value=2)]),
            OrchestratorNode(context=ros_context), PlannerNode(context=ros_context), AgentNode(context=ros_context)]
    try:
        readers = {(n.get_name(), s.topic_name): s.qos_profile.history for n in made for s in n.subscriptions
                   if s.topic_name in sealed}
        writers = {(n.get_name(), p.topic_name): p.qos_profile.history for n in made for p in n.publishers}
    finally:
        for node in made:
            node.destroy_node()
    assert {("world", "/uav/action"), ("orchestrator", "/uav/status"), ("planner", "/world/map"),
            ("uav_0", "/world/map"), ("uav_0", "/world/tick")} <= set(readers), sorted(readers)
    assert all(h == HistoryPolicy.KEEP_ALL for h in readers.values()), readers
    assert writers and all(h == HistoryPolicy.KEEP_LAST for h in writers.values()), writers

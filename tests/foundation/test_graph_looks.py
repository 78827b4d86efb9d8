"""graph_looks: the nodes of one process share one graph query per topic and half watch period."""
from __future__ import annotations

import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import Int64

from uav_crowd_common import graph_looks

TOPIC = "/graph_looks_probe"


def _seen(pairs) -> set:
    return {name for name, _ in pairs}


def test_nodes_of_a_context_share_one_look_until_it_is_max_age_old(ros_context):
    first, second, talker = (rclpy.create_node(n, context=ros_context) for n in ("look_a", "look_b", "talker_1"))
    executor = SingleThreadedExecutor(context=ros_context)
    nodes = [first, second, talker]
    for node in nodes:
        executor.add_node(node)
    try:
        talker.create_publisher(Int64, TOPIC, 10)
        deadline = time.monotonic() + 10
        while "talker_1" not in _seen(graph_looks.topic_publishers(first, TOPIC, 0.0)):
            assert time.monotonic() < deadline, "the publisher never showed in the graph"
            executor.spin_once(timeout_sec=0.05)
        looked = graph_looks.topic_publishers(first, TOPIC, 0.0)
        late = rclpy.create_node("talker_2", context=ros_context)
        nodes.append(late)
        late.create_publisher(Int64, TOPIC, 10)
        executor.add_node(late)
        while len(first.get_publishers_info_by_topic(TOPIC)) < 2:
            assert time.monotonic() < deadline, "the second publisher never showed in the graph"
            executor.spin_once(timeout_sec=0.05)
        # another node of the process, within max_age: the first node's answer, no new query
        assert graph_looks.topic_publishers(second, TOPIC, 60.0) is looked
        assert _seen(looked) == {"talker_1"}
        # past max_age: a fresh look sees the newcomer
        assert _seen(graph_looks.topic_publishers(second, TOPIC, 0.0)) == {"talker_1", "talker_2"}
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()

"""Fleet-wide traffic with less per-message work: a drained subscription takes every queued
message in one executor callback (uav_crowd_common.drain), and the agents of a process
deserialize a fleet-wide message once (uav_agent.shared)."""
from __future__ import annotations

import time

import rclpy
from rclpy.serialization import serialize_message
from std_msgs.msg import Int64

from uav_agent.shared import SharedDecoder
from uav_crowd_common import qos
from uav_crowd_common.drain import create_drained_subscription


def test_one_callback_takes_every_queued_message_in_order(ros_context, spin_until):
    node = rclpy.create_node("drain_probe", context=ros_context)
    executor = rclpy.executors.SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    got, infos = [], []
    try:
        pub = node.create_publisher(Int64, "/test/drain", qos.LOCKSTEP)
        create_drained_subscription(node, Int64, "/test/drain", lambda m, i: (got.append(m.data), infos.append(i)),
                                    qos.LOCKSTEP, with_info=True)
        assert spin_until(executor, lambda: pub.get_subscription_count() == 1)
        for k in range(150):   # more than a tick of 100 UAVs
            pub.publish(Int64(data=k))
        time.sleep(1.0)        # all queued before the executor looks
        executor.spin_once(timeout_sec=1.0)
        assert got == list(range(150))
        assert all("source_timestamp" in i for i in infos)
    finally:
        executor.shutdown()
        node.destroy_node()


def test_the_same_bytes_give_the_same_message_and_new_bytes_a_new_one():
    decode = SharedDecoder(Int64)
    one, two = serialize_message(Int64(data=1)), serialize_message(Int64(data=2))
    first = decode(one)
    assert decode(bytes(one)) is first and first.data == 1
    assert decode(two).data == 2 and decode(one) is not first

"""OneShots: one-shot timeouts that fire once, can be re-armed and cancelled, and keep one
timer per key instead of creating and destroying one per use."""
from __future__ import annotations

import time

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from uav_crowd_common.oneshots import OneShots


def _rig(ros_context):
    node = Node("oneshots_probe", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    return node, executor, OneShots(node)


def _spin_for(executor, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.005)


def test_fires_once_and_rearming_reuses_the_timer(ros_context):
    node, executor, shots = _rig(ros_context)
    fired = []
    shots.after("k", 0.02, lambda: fired.append(1))
    assert "k" in shots
    _spin_for(executor, 0.15)
    assert fired == [1], "fires exactly once"
    assert "k" not in shots
    timers_before = len(list(node.timers))
    for _ in range(5):
        shots.after("k", 0.02, lambda: fired.append(2))
        _spin_for(executor, 0.08)
    assert fired == [1, 2, 2, 2, 2, 2]
    assert len(list(node.timers)) == timers_before, "re-arming the same delay creates no timer"
    node.destroy_node()


def test_cancel_and_replace(ros_context):
    node, executor, shots = _rig(ros_context)
    fired = []
    shots.after("a", 0.03, lambda: fired.append("a"))
    shots.cancel("a")
    shots.cancel("never armed")   # a no-op
    shots.after("b", 0.03, lambda: fired.append("b-old"))
    shots.after("b", 0.03, lambda: fired.append("b-new"))   # replaces, restarts
    shots.after("c", 0.5, lambda: fired.append("c-long"))
    shots.after("c", 0.01, lambda: fired.append("c-short"))   # another delay: a new timer
    _spin_for(executor, 0.2)
    assert fired == ["c-short", "b-new"]
    node.destroy_node()


def test_a_callback_may_rearm_its_own_key(ros_context):
    node, executor, shots = _rig(ros_context)
    fired = []

    def again():
        fired.append(len(fired))
        if len(fired) < 3:
            shots.after("poll", 0.01, again)
    shots.after("poll", 0.01, again)
    _spin_for(executor, 0.3)
    assert fired == [0, 1, 2]
    node.destroy_node()

"""uav_crowd_common.executor.LockstepExecutor: callbacks run as rclpy's SingleThreadedExecutor
runs them, with one wait-set build fewer per callback, and everything that must wake it still does."""
from __future__ import annotations

import rclpy
import rclpy.executors
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.executors import SingleThreadedExecutor
from rclpy.task import Future
from std_msgs.msg import Int64
from std_srvs.srv import Trigger

from uav_crowd_common import qos
from uav_crowd_common.executor import LockstepExecutor

MESSAGES = 40


class _CountingRclpy:
    """rclpy's C module as the executors see it, counting the wait sets they build."""

    def __init__(self, real):
        self._real, self.wait_sets = real, 0

    def __getattr__(self, name):
        return getattr(self._real, name)

    def WaitSet(self, *args):   # noqa: N802 - rclpy's name
        self.wait_sets += 1
        return self._real.WaitSet(*args)


def _builds_per_message(executor_cls, context, monkeypatch, spin_until) -> tuple[float, list]:
    counting = _CountingRclpy(rclpy.executors._rclpy)
    monkeypatch.setattr(rclpy.executors, "_rclpy", counting)
    node = rclpy.create_node(f"exec_{executor_cls.__name__.lower()}", context=context)
    got = []
    pub = node.create_publisher(Int64, "/exec_test/n", qos.LOCKSTEP)
    node.create_subscription(Int64, "/exec_test/n", lambda m: got.append(m.data), qos.LOCKSTEP)
    executor = executor_cls(context=context)
    executor.add_node(node)
    try:
        assert spin_until(executor, lambda: pub.get_subscription_count() == 1)
        counting.wait_sets = 0
        for k in range(MESSAGES):
            executor.spin_once(timeout_sec=0.01)   # idle between ticks: nothing has come
            pub.publish(Int64(data=k))
            assert spin_until(executor, lambda: len(got) == k + 1, step_s=1.0)
        return counting.wait_sets / MESSAGES, got
    finally:
        executor.shutdown()
        node.destroy_node()


def test_one_wait_set_per_message_where_rclpys_builds_two(ros_context, monkeypatch, spin_until):
    stock, got_stock = _builds_per_message(SingleThreadedExecutor, ros_context, monkeypatch, spin_until)
    lean, got_lean = _builds_per_message(LockstepExecutor, ros_context, monkeypatch, spin_until)
    assert got_stock == got_lean == list(range(MESSAGES))   # every message, in order
    # a message and an idle wait between two: rclpy wakes once more for its own "work done"
    # guard after each callback (3 builds), this executor does not (2)
    assert stock >= 2.8, stock
    assert lean <= 2.2, lean


def test_a_coroutine_awaiting_a_future_completes(ros_context, spin_until):
    """The orchestrator's service handlers await the episode's map: the future's completion
    must still wake the executor, and the reply must reach the client."""
    node = rclpy.create_node("exec_coroutine", context=ros_context)
    ready = Future()

    async def answer(_req, res):
        await ready
        res.success, res.message = True, ready.result()
        return res

    node.create_service(Trigger, "/exec_test/wait", answer,
                        callback_group=MutuallyExclusiveCallbackGroup())
    client = node.create_client(Trigger, "/exec_test/wait")
    executor = LockstepExecutor(context=ros_context)
    executor.add_node(node)
    try:
        assert spin_until(executor, client.service_is_ready)
        call = client.call_async(Trigger.Request())
        node.create_timer(0.2, lambda: ready.done() or ready.set_result("map arrived"))
        assert spin_until(executor, call.done, timeout_s=10.0)
        assert call.result().success and call.result().message == "map arrived"
    finally:
        executor.shutdown()
        node.destroy_node()


def test_shutdown_wakes_a_waiting_spin(ros_context):
    """A context shutdown (SIGINT, the world's last episode) ends spin() at once."""
    import threading
    import time

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_context.get_domain_id())
    node = rclpy.create_node("exec_shutdown", context=context)
    executor = LockstepExecutor(context=context)
    executor.add_node(node)
    ended = threading.Event()

    def spin():
        try:
            executor.spin()
        except rclpy.executors.ExternalShutdownException:
            pass
        ended.set()
    worker = threading.Thread(target=spin, daemon=True)
    worker.start()
    time.sleep(0.3)
    assert not ended.is_set()
    context.shutdown()
    assert ended.wait(5.0)

"""Subscriptions that take every queued message per executor wake-up.

rclpy's executors take one message per subscription per wait, and rebuild the whole wait set
(every entity of the node) for the next: a reader that N UAVs write to once a tick (the
world's /uav/action, the orchestrator's /uav/status and /uav/outcome) cost N wake-ups a tick,
the largest share of the world's and the orchestrator's CPU at N = 100-200. Here the callback
the executor calls takes what else is already queued too, in the reader's (arrival) order,
up to a bound so that one topic cannot starve the node's others.
"""
from __future__ import annotations

from typing import Callable

from uav_crowd_common.qos import FLEET_DEPTH


def create_drained_subscription(node, msg_type, topic: str, handler: Callable, qos,
                                with_info: bool = False, limit: int = FLEET_DEPTH, **kwargs):
    """node.create_subscription(...) whose callback is `handler(msg)` (`with_info`:
    `handler(msg, message_info)`) for the message the executor took, then for each one still
    queued, at most `limit` in all."""
    subscription = None

    def take_rest() -> None:
        for _ in range(limit - 1):
            with subscription.handle:
                taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
            if taken is None:
                return
            handler(*taken) if with_info else handler(taken[0])

    # rclpy passes the message info to a callback of two parameters only
    def on_message_info(msg, info) -> None:
        handler(msg, info)
        take_rest()

    def on_message(msg) -> None:
        handler(msg)
        take_rest()

    subscription = node.create_subscription(msg_type, topic, on_message_info if with_info else on_message,
                                            qos, **kwargs)
    return subscription

"""One graph query per process, name and half watch period for the graph watches of its nodes.

Every SecureNode looks at the graph once a second (who publishes the names it owns). The agents
of a container (uav_agent.container) share one context, so one DDS participant and one view of
the graph, and each asked for the same thing: K agents x N publishers of /uav/action, each an
rclpy TopicEndpointInfo built in Python, every second. At N = 100 (10 agents a process) that
was two thirds of a container's CPU under cProfile, 45 ms CPU a second unprofiled
(benchmarks/graph_watch.py; 9 ms shared). Here the first node that asks queries; the
others of its context reuse the answer while it is younger than `max_age_s`, so a look is at
most that much older than it was.
"""
from __future__ import annotations

import threading
import time
import weakref

_lock = threading.Lock()
# context -> {topic: (monotonic time, [(node name, namespace)])}; a context shut down goes too
_answers: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def topic_publishers(node, topic: str, max_age_s: float) -> list[tuple[str, str]]:
    """(node name, namespace) of each publisher of `topic`, as `node`'s participant sees it."""
    now = time.monotonic()
    with _lock:
        held = _answers.setdefault(node.context, {}).get(topic)
    if held is not None and now - held[0] < max_age_s:
        return held[1]
    found = [(info.node_name, info.node_namespace) for info in node.get_publishers_info_by_topic(topic)]
    with _lock:
        _answers[node.context][topic] = (now, found)
    return found

"""Watching the ROS graph: which of the expected peers have been discovered.

A node that polls these while it waits says on its log, every REPORT_EVERY_S, what it is
still waiting for ("waiting for 5 UAV agents: 2 seen ..."), so a user whose peers start
elsewhere (a split deployment) sees the wait and what ends it."""
from __future__ import annotations

import time
import weakref

from uav_crowd_common.names import NODE_VIZ

REPORT_EVERY_S = 2.0
_waiting: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()   # node -> (since, last report)
OBSERVERS = frozenset({NODE_VIZ})   # nodes that watch the run and take no part in it


def missing_peers(node, expected: list[str]) -> list[str]:
    """Names in `expected` that `node` does not yet see in the graph."""
    seen = set(node.get_node_names())
    missing = [name for name in expected if name not in seen]
    if missing:
        _report(node, describe_wait(expected, missing))
    return missing


def describe_wait(expected: list[str], missing: list[str]) -> str:
    """'waiting for 5 UAV agents: 2 seen (uav_2, uav_3, uav_4 missing); planner' style."""
    from uav_crowd_common import names

    agents = [n for n in expected if n.startswith(names.NODE_AGENT_PREFIX)]
    gone = [n for n in missing if n in agents]
    parts = []
    if agents:
        shown = ", ".join(gone[:5]) + (", ..." if len(gone) > 5 else "")
        parts.append(f"{len(agents)} UAV agents: {len(agents) - len(gone)} seen"
                     + (f" ({shown} missing)" if gone else ""))
    parts += [n for n in missing if n not in agents]
    return "waiting for " + "; ".join(parts)


def _report(node, text: str) -> None:
    now = time.monotonic()
    since, last = _waiting.get(node, (now, now))
    if now - last >= REPORT_EVERY_S:
        limit = _parameter(node, "discovery_timeout_s")
        left = (f" ({now - since:.0f} s of discovery_timeout_s {limit:g}; peers started "
                f"elsewhere or later: raise it, docs/running.md)") if limit else ""
        node.get_logger().info(text + left)
        last = now
    _waiting[node] = (since, last)


def _parameter(node, name: str):
    try:
        return node.get_parameter(name).value if node.has_parameter(name) else None
    except Exception:  # noqa: BLE001 - only decorates a log line
        return None


def missing_endpoints(node, n_uavs: int) -> list[str]:
    """The lockstep topics whose publishers/subscribers are not all in the graph yet.

    Node names show up before their endpoints; a message sent before its subscriber is
    matched is lost (volatile QoS), so the world waits for these before its first tick.
    Observers (the viz node) are not counted: an observer's subscription must not stand in
    for an agent's that is not matched yet."""
    from uav_crowd_common import names

    def count_subscribers(topic: str) -> int:
        return sum(i.node_name not in OBSERVERS for i in node.get_subscriptions_info_by_topic(topic))

    need = [  # (topic, publishers, subscribers) at least
        (names.WORLD_TICK, 1, n_uavs + 1), (names.ORCH_ASSIGNMENTS, 1, n_uavs + 1),
        (names.UAV_STATUS, n_uavs, 1), (names.UAV_OUTCOME, n_uavs, 1), (names.UAV_ACTION, n_uavs, 1)]
    missing = [f"{topic} ({node.count_publishers(topic)}/{pubs} publishers, "
               f"{count_subscribers(topic)}/{subs} subscribers)"
               for topic, pubs, subs in need
               if node.count_publishers(topic) < pubs or count_subscribers(topic) < subs]
    if missing:
        _report(node, "waiting for the peers' endpoints: " + "; ".join(missing))
    return missing

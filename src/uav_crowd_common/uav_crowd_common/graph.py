"""Watching the ROS graph: which of the expected peers have been discovered."""
from __future__ import annotations

from uav_crowd_common.names import NODE_VIZ

OBSERVERS = frozenset({NODE_VIZ})   # nodes that watch the run and take no part in it


def missing_peers(node, expected: list[str]) -> list[str]:
    """Names in `expected` that `node` does not yet see in the graph."""
    seen = set(node.get_node_names())
    return [name for name in expected if name not in seen]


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
    return [f"{topic} ({node.count_publishers(topic)}/{pubs} publishers, "
            f"{count_subscribers(topic)}/{subs} subscribers)"
            for topic, pubs, subs in need
            if node.count_publishers(topic) < pubs or count_subscribers(topic) < subs]

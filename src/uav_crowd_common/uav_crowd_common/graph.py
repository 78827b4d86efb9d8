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
UNNAMED = "_NODE_NAME_UNKNOWN_"   # an endpoint's node, before its participant has said which (rmw)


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
    The agents of a container share one reader of /world/tick and one of
    /orchestrator/assignments (uav_agent.fleet_reader), so those readers are counted by DDS
    participant, not by node, and with no word of the layout (containers may start on their
    own, elsewhere): each participant holding an agent's /uav/status publisher must hold an
    agent's reader of both, besides the orchestrator's of the tick and `node`'s (the world's)
    of the assignments. Only these nodes count: an observer's (the viz node's) subscription
    must not stand in for an agent's that is not matched yet."""
    from uav_crowd_common import names

    def count_subscribers(topic: str) -> int:
        return sum(i.node_name not in OBSERVERS for i in node.get_subscriptions_info_by_topic(topic))

    missing = [f"{topic} ({node.count_publishers(topic)}/{n_uavs} publishers, {count_subscribers(topic)}/1 subscribers)"
               for topic in (names.UAV_STATUS, names.UAV_OUTCOME, names.UAV_ACTION)
               if node.count_publishers(topic) < n_uavs or count_subscribers(topic) < 1]
    # a publisher whose node is not known yet may be an agent's: its participant is waited for
    agents = _by_participant(node.get_publishers_info_by_topic(names.UAV_STATUS), n_uavs, UNNAMED)
    for topic, peer in ((names.WORLD_TICK, names.NODE_ORCHESTRATOR), (names.ORCH_ASSIGNMENTS, node.get_name())):
        readers = node.get_subscriptions_info_by_topic(topic)
        held = _by_participant(readers, n_uavs)
        unread = [p for p in agents if p not in held]   # agent participants with no reader of topic
        peer_in = any(i.node_name == peer for i in readers)
        if node.count_publishers(topic) < 1 or unread or not peer_in:
            gone = sorted((a for p in unread for a in agents[p]), key=lambda a: (names.agent_index(a) is None,
                                                                                  names.agent_index(a) or 0, a))
            shown = ", ".join(gone[:5]) + (", ..." if len(gone) > 5 else "")
            missing.append(f"{topic} ({node.count_publishers(topic)}/1 publishers; subscribers: {peer}'s "
                           f"{'in' if peer_in else 'missing'}, {len(agents) - len(unread)}/{len(agents)} "
                           f"agent participants" + (f" (none for {shown})" if unread else "") + ")")
    if missing:
        _report(node, "waiting for the peers' endpoints: " + "; ".join(missing))
    return missing


def _by_participant(endpoints, n_uavs: int, also: str = "") -> dict:
    """{DDS participant: [agent node names]} of the agents' endpoints among `endpoints` (and
    of the node named `also`). The first 12 bytes of an endpoint's gid are its participant's
    GUID prefix (Fast DDS), common to all the endpoints of one context (a container's agents)."""
    from uav_crowd_common import names

    found: dict = {}
    for info in endpoints:
        if names.agent_index(info.node_name, n_uavs) is not None or info.node_name == also:
            found.setdefault(bytes(info.endpoint_gid[:12]), []).append(info.node_name)
    return found

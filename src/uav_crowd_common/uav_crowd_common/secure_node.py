"""The ROS side of the control plane guard (uav_crowd_common.security): one per node.

    self.secure = SecureNode(self)                     # reads $UAV_CROWD_KEYSTORE
    pub.publish(self.secure.seal(names.WORLD_TICK, msg))
    if not self.secure.admit(names.WORLD_TICK, msg): return     # first line of a handler
It also publishes the node's refusal counters on /security/refusals (SecurityCounters, when
they change, and again when a reader joins: a world that starts later refuses counters sealed
before it as stale) and watches the graph: any node not permitted by the policy that publishes or
serves one of `owned` names is warned about (naming it) and counted as foreign_endpoint.
Without a keystore the node runs unsecured (SROS2 without ROS_SECURITY_ENABLE) and says so.
"""
from __future__ import annotations

import array
import hashlib
import os
import time
from typing import Iterable, Optional

from rclpy.qos import DurabilityPolicy, QoSProfile

from uav_crowd_msgs.msg import Seal, SecurityCounters

from uav_crowd_common import graph_looks, qos
from uav_crowd_common.field_limits import FieldLimits
from uav_crowd_common.graph import UNNAMED
from uav_crowd_common.security.framing import canonical
from uav_crowd_common.security.guard import FOREIGN_ENDPOINT, PUBLISH, REASONS, REQUEST, SERVE, Guard, Refusal
from uav_crowd_common.security.keystore import KEYSTORE_ENV, Keystore
from uav_crowd_common.security.policy import REFUSALS

WATCH_PERIOD_S = 1.0
COUNTERS_SENT_WITHIN_S = 1.5 * WATCH_PERIOD_S   # a change of a node's counters is on the topic by then
UNKNOWN_LOOKS_S = 10.0
_LOGGED_PER_REASON = 20   # warnings per (name, reason); the counters keep counting
_LIVE = qos.inbox(QoSProfile(depth=qos.EPISODE_RESULTS.depth, reliability=qos.EPISODE_RESULTS.reliability,
                             durability=DurabilityPolicy.VOLATILE))


def seal_with(guard: Guard, name: str, msg, bound: bytes = b"", side: str = PUBLISH):
    """msg with the Seal `guard` makes for it (in place, a broadcast's per-UAV tags included)."""
    signer, seq, sig, tag_for, tag_bytes = guard.seal_tagged(name, msg, bound, side)
    msg.seal = Seal(signer=signer, seq=seq, signature=sig, tag_for=tag_for, tags=array.array("B", tag_bytes))
    return msg


def check_seal(guard: Guard, name: str, msg, side: str = PUBLISH, bound: bytes = b"",
               fields=None) -> Optional[Refusal]:
    """guard's verdict on msg under its own Seal (Guard.check)."""
    s = msg.seal
    return guard.check(name, msg, s.signer, s.seq, s.signature, side, bound, fields=fields,
                       tag_for=s.tag_for, tag_bytes=s.tags)


def request_digest(req) -> bytes:
    """What a reply's seal also covers: its request (a reply cannot be moved to another)."""
    return hashlib.sha256(canonical(req, finite=False)).digest()


class SecureNode:
    def __init__(self, node, owned: Iterable[str] = (), keystore: Optional[str] = None):
        self.node = node
        path = keystore or os.environ.get(KEYSTORE_ENV, "")
        self.keystore = Keystore(path, node.get_name()) if path else None
        self.guard: Optional[Guard] = None
        self._owned, self._foreign, self._sent = tuple(owned), set(), None
        self._readers, self._resend = 0, 0   # readers of the counters; timer ticks to send again
        self._unknown_since: dict = {}   # name -> when an unnamed endpoint was first seen on it
        self._unknown_now: set = set()   # names with one in the current look
        self.limits = FieldLimits(self)   # every field within its type's limits
        if self.keystore is None:
            node.get_logger().warning(f"no keystore ({KEYSTORE_ENV} unset): running unsecured, "
                                      "any participant on this domain may speak for any other")
            return
        ks = self.keystore
        self.guard = Guard.of(ks)
        self._pub = node.create_publisher(SecurityCounters, REFUSALS, qos.EPISODE_RESULTS,
                                          event_callbacks=qos.QUIET_PUB)   # no waitables in a fleet's wait sets
        node.create_timer(WATCH_PERIOD_S, self._on_timer)

    @property
    def enabled(self) -> bool:
        return self.guard is not None

    def seal(self, name: str, msg, bound: bytes = b"", side: str = PUBLISH):
        """msg with its seal filled (in place); returned for publish(...)."""
        return msg if self.guard is None else seal_with(self.guard, name, msg, bound, side)

    def admit(self, name: str, msg, side: str = PUBLISH, bound: bytes = b"") -> bool:
        """True when msg may have effect; a refusal is counted and logged (bounded)."""
        return self.refused(name, msg, side, bound) is None

    def refused(self, name: str, msg, side: str = PUBLISH, bound: bytes = b"") -> Optional[Refusal]:
        """admit's decision: None, or the (counted, logged) Refusal with its reason and text."""
        if self.guard is None:
            return self.limits.refused(name, msg, side)
        refusal = check_seal(self.guard, name, msg, side, bound,
                             fields=lambda: self.limits.refusal(name, msg, side))
        if refusal is None:
            self.limits.admitted(name, msg)
            return None
        if self.guard.by_name[(name, refusal.reason)] <= _LOGGED_PER_REASON:
            self.node.get_logger().warning(f"refused ({refusal.reason}): {refusal.text}")
        return refusal

    def request_refused(self, name: str, req) -> str:
        """"" when req may have effect; else its reply's text, naming the reason and what
        failed (a field's limit, the signature, the sender): the client sees why."""
        refusal = self.refused(name, req, REQUEST)
        return "" if refusal is None else f"refused ({refusal.reason}): {refusal.text}"

    def seal_reply(self, name: str, res, req):
        return self.seal(name, res, request_digest(req), SERVE)

    def admit_reply(self, name: str, res, req) -> bool:
        return self.admit(name, res, SERVE, request_digest(req))

    def count(self, name: str, reason: str, text: str) -> None:
        """A refusal decided outside the guard (the orchestrator's credential check)."""
        if self.guard is None:
            return
        self.guard.count(name, reason)
        if self.guard.by_name[(name, reason)] <= _LOGGED_PER_REASON:
            self.node.get_logger().warning(f"refused ({reason}): {text}")

    def counts(self) -> dict:
        return {k: v for k, v in self.guard.counts.items() if v} if self.guard else {}

    def report(self) -> None:
        """On shutdown: the node's refusals, one line (parsed by tests/system/test_rogue.py)."""
        if self.guard is not None:
            if self.node.context.ok():   # a last look: a short run may end between two looks
                self._look()
            counts = ", ".join(f"{r} {n}" for r, n in self.counts().items())
            print(f"{self.node.get_name()} refused messages: {counts or 'none'}", flush=True)

    # ---- graph watch and counters ---------------------------------------------------------------
    def counters(self) -> SecurityCounters:
        """The node's refusal counters now, sealed."""
        counts = [self.guard.counts[r] for r in REASONS]
        return self.seal(REFUSALS, SecurityCounters(stamp=self.node.get_clock().now().to_msg(),
                                                    node=self.node.get_name(), reasons=list(REASONS), counts=counts))

    def _on_timer(self) -> None:
        self._look()
        readers = self._pub.get_subscription_count()
        if readers > self._readers:   # twice: the reader may match this writer after it matched
            self._resend = 2
        self._readers = readers
        counts = tuple(self.guard.counts[r] for r in REASONS)
        if counts != self._sent or self._resend:
            self._sent, self._resend = counts, max(self._resend - 1, 0)
            self._pub.publish(self.counters())

    def _look(self) -> None:
        try:
            self._watch()
        except Exception as exc:   # a graph query during shutdown: next time
            self.node.get_logger().debug(f"graph watch: {exc}")

    def _permitted(self, node_name: str, entries) -> bool:
        role = self.guard.directory.roles.get(node_name)
        return role is not None and self.guard.policy.matches(entries, node_name, role)

    def _watch(self) -> None:
        node, policy = self.node, self.guard.policy
        topics = [n for n in self._owned if policy.rule(n) and policy.rule(n).publish]
        services = [n for n in self._owned if policy.rule(n) and policy.rule(n).serve]
        self._unknown_now = set()
        for name in topics:   # one query per process for all its nodes (agent containers)
            for other, _ in graph_looks.topic_publishers(node, name, WATCH_PERIOD_S / 2):
                self._foreign_if(other, name, policy.rule(name).publish)
        if services:
            for other, ns in node.get_node_names_and_namespaces():
                try:
                    served = {n for n, _ in node.get_service_names_and_types_by_node(other, ns)}
                except Exception as exc:   # a node going away: the others are still looked at
                    node.get_logger().debug(f"graph watch: {other}: {exc}")
                    continue
                for name in services:
                    if name in served:
                        self._foreign_if(other, name, policy.rule(name).serve)
        self._unknown_since = {n: t for n, t in self._unknown_since.items() if n in self._unknown_now}

    def _unknown_for_long(self, name: str) -> bool:
        """rmw names an endpoint so while its participant's node list has not arrived (every
        start-up): foreign only if still so UNKNOWN_LOOKS_S after it was first seen."""
        self._unknown_now.add(name)
        first = self._unknown_since.setdefault(name, time.monotonic())
        return time.monotonic() - first > UNKNOWN_LOOKS_S

    def _foreign_if(self, other: str, name: str, entries) -> None:
        if other == UNNAMED and not self._unknown_for_long(name):
            return
        if self._permitted(other, entries) or (other, name) in self._foreign:
            return
        self._foreign.add((other, name))
        self.guard.count(name, FOREIGN_ENDPOINT)
        self.node.get_logger().warning(f"node {other!r} is publishing or serving {name} "
                                       "without the policy's permission: its messages are refused")


class RefusalBoard:
    """The world's view of every node's refusal counters (its own included), as a table."""

    def __init__(self, node, secure: SecureNode):
        self.secure, self.latest = secure, {}
        if secure.enabled:   # only counters sent while it listens (a node sends them again to a new reader):
            # the topic's history was sealed before this node's guard, so it would be refused as stale
            node.create_subscription(SecurityCounters, REFUSALS, self._on_counters, _LIVE,
                                     event_callbacks=qos.QUIET_SUB)

    def _on_counters(self, msg) -> None:
        if self.secure.admit(REFUSALS, msg):
            self.latest[msg.node] = dict(zip(msg.reasons, msg.counts))

    def table(self) -> str:
        if not self.secure.enabled:
            return "refused messages: not checked (no keystore)"
        rows = {**self.latest, self.secure.node.get_name(): dict(self.secure.guard.counts)}
        w = max(map(len, REASONS)) + 2
        head = f"{'refused messages':18s}" + "".join(f"{r:>{w}s}" for r in REASONS)
        lines = [head] + [f"{n:18s}" + "".join(f"{c.get(r, 0):{w}d}" for r in REASONS)
                          for n, c in sorted(rows.items())]
        return "\n".join(lines)

"""QoS profiles, one per kind of traffic; a reader of a topic anyone can publish on takes its
kind's profile through `inbox`."""
import copy

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from uav_crowd_common import names

# Per-tick endpoints go without rclpy's default incompatible-QoS/type event handlers: each
# handler is a waitable that the executor re-adds on every wake-up, a fifth of an agent's CPU
# per tick (benchmarks/system_ticks.py). Our own endpoints all take their profiles from this
# module, so they match; the map and the orchestrator's status subscription keep handlers.
QUIET_PUB = PublisherEventCallbacks(use_default_callbacks=False)
QUIET_SUB = SubscriptionEventCallbacks(use_default_callbacks=False)

# A keep-last history on a keyless topic is one queue for all of its writers: the world's
# /uav/action and the orchestrator's /uav/status readers hold one message per UAV a tick, and
# the next tick's may come before the executor has taken them all. Below 2N a message would be
# replaced unseen (depth 100 dropped actions past 100 agents). The nodes' readers now keep all
# (inbox); the depth still bounds each writer's unacknowledged history and the views' readers.
FLEET_DEPTH = 2 * names.MAX_UAVS + 16

# The map is published once per episode; late joiners must still get it.
MAP = QoSProfile(
    depth=1,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
# Lockstep traffic: nothing may be dropped, and a tick's messages must all arrive.
LOCKSTEP = QoSProfile(
    depth=FLEET_DEPTH,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
# Per-episode results (payments, metrics): a late subscriber still gets the last few.
EPISODE_RESULTS = QoSProfile(
    depth=10,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


def inbox(profile: QoSProfile) -> QoSProfile:
    """`profile` for a reader: keep-all history. A keep-last reader holds one queue for all of a
    topic's writers, so a participant without a key that publishes faster than the node takes
    replaces authentic samples unseen: the rogue of tests/system/test_rogue.py forges a map each
    tick, and the planner's depth-1 map reader lost an episode's map to it (its routes then
    refused, the agents flying on the policy alone). A keep-all reader drops nothing; what it
    cannot hold yet the reliable writers send again. Writers stay keep-last: a keep-all writer
    would block on a reader that never acknowledges."""
    reader = copy.copy(profile)
    reader.history = HistoryPolicy.KEEP_ALL
    return reader


def status(deadline_s: float) -> QoSProfile:
    """/uav/status: reliable, with a deadline and an automatic liveliness lease of deadline_s.

    DDS matches a publisher only if it offers a deadline and lease no longer than the
    subscriber requests, so UAV agents must publish with this profile and the same (or a
    shorter) deadline_s as the orchestrator's heartbeat_deadline_s; otherwise the two never
    connect (an incompatible-QoS event, which the orchestrator logs)."""
    from rclpy.duration import Duration
    from rclpy.qos import LivelinessPolicy

    period = Duration(nanoseconds=int(deadline_s * 1e9))
    return QoSProfile(
        depth=FLEET_DEPTH,
        history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
        deadline=period,
        liveliness=LivelinessPolicy.AUTOMATIC,
        liveliness_lease_duration=period,
    )


MAP_IN, LOCKSTEP_IN, EPISODE_RESULTS_IN = inbox(MAP), inbox(LOCKSTEP), inbox(EPISODE_RESULTS)


# Services: the default depth (10) drops requests when more than 10 arrive at once.
SERVICE = QoSProfile(
    depth=256,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


def introspect(node, service, contents: bool = True) -> None:
    """Publish `service`'s requests and responses on `<service>/_service_event` (service
    introspection, REP 2012), which the recorder keeps like any topic. `contents=False` sends
    who/when/sequence only: for a request that carries a credential token."""
    from rclpy.service_introspection import ServiceIntrospectionState

    state = ServiceIntrospectionState.CONTENTS if contents else ServiceIntrospectionState.METADATA
    service.configure_introspection(node.get_clock(), SERVICE, state)

"""QoS profiles, one per kind of traffic."""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# The map is published once per episode; late joiners must still get it.
MAP = QoSProfile(
    depth=1,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
# Lockstep traffic: nothing may be dropped, and a tick's messages must all arrive.
LOCKSTEP = QoSProfile(
    depth=100,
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
        depth=100,
        history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
        deadline=period,
        liveliness=LivelinessPolicy.AUTOMATIC,
        liveliness_lease_duration=period,
    )


# Services: the default depth (10) drops requests when more than 10 arrive at once.
SERVICE = QoSProfile(
    depth=256,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

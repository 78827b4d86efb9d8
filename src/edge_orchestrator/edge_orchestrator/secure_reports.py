"""Status and outcome reports under the keystore: their HMAC envelope is their seal.

A UAV's report is already signed (edge_orchestrator.core.credentials; the runner signs the
same bodies), so a secured node checks that envelope with the registry, as the core will,
but before the report is buffered for its tick: a forged or replayed report then never
stands in for the real one, and it is counted with the guard's reasons, not the episode's.
Its sequence must also rise above every earlier one of that UAV and kind, across episodes,
and be fresh (a secured agent's sequence is time-based, as a seal's: enrolment.TimedParticipant).
"""
from __future__ import annotations

from edge_orchestrator.core import validation as v
from uav_crowd_common.security import guard as g

_REASONS = {v.UNSIGNED: g.UNSIGNED, v.BAD_SIGNATURE: g.BAD_SIGNATURE, v.REPLAYED: g.REPLAYED,
            v.UNKNOWN_UAV: g.UNKNOWN_SIGNER, v.ID_MISMATCH: g.NOT_PERMITTED}


def admit_report(secure, name: str, registry, envelope) -> bool:
    """True when the report may be offered to the core (always, unsecured)."""
    if not secure.enabled:
        return True
    try:
        registry.authenticate(envelope)
    except v.Rejected as rej:
        secure.count(name, _REASONS.get(rej.reason, g.BAD_FIELD), f"{name}: {rej}")
        return False
    except Exception as exc:   # a malformed envelope: refused, never raised
        secure.count(name, g.BAD_FIELD, f"{name}: {type(exc).__name__}")
        return False
    # the registry's last seq starts again with each episode's facade; the UAV's does not
    refusal = secure.guard.fresh(name, envelope.uav_id, envelope.seq)
    if refusal is not None:
        secure.node.get_logger().debug(f"refused ({refusal.reason}): {refusal.text}")
    return refusal is None

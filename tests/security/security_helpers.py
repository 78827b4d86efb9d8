"""Guards of a throwaway keystore, one per enclave, on a clock the test moves."""
from __future__ import annotations

from uav_crowd_bringup.keystore_cli import create_system_keystore
from uav_crowd_common.security.guard import Guard
from uav_crowd_common.security.keystore import Keystore


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def guards(path: str, n_uavs: int = 2, clock=None) -> dict:
    create_system_keystore(path, n_uavs)
    out = {}
    for ident in ("world", "orchestrator", "planner", *(f"uav_{i}" for i in range(n_uavs))):
        ks = Keystore(path, ident)
        out[ident] = Guard.of(ks, clock or Clock())
    return out


def sealed(guard: Guard, name: str, msg, bound: bytes = b""):
    """msg sealed as SecureNode.seal does (with a broadcast's per-UAV tags)."""
    import array

    from uav_crowd_msgs.msg import Seal

    signer, seq, sig, tag_for, tags = guard.seal_tagged(name, msg, bound)
    msg.seal = Seal(signer=signer, seq=seq, signature=sig, tag_for=tag_for, tags=array.array("B", tags))
    return msg


def check(guard: Guard, name: str, msg, side: str = "publish", bound: bytes = b""):
    """The refusal's reason, None when admitted."""
    s = msg.seal
    r = guard.check(name, msg, s.signer, s.seq, s.signature, side, bound, tag_for=s.tag_for, tag_bytes=s.tags)
    return None if r is None else r.reason

"""Signed reports a participant sends: status, heartbeat, outcome.

A report is a `SignedEnvelope` (uav_id, seq, payload bytes, signature). The payload is
canonical JSON (sorted keys, no spaces) holding the same uav_id, so an envelope whose
payload names another UAV is refused as an id mismatch. `Participant` is the UAV-side
helper that keeps the sequence counter and signs; agents, tests and the demo use it.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Optional

from .credentials import Credential, sign_message
from .validation import BAD_TYPE, OVERSIZED, MAX_PAYLOAD_BYTES, Rejected, check_bytes

KINDS = ("status", "heartbeat", "outcome")
# UavStatus.state codes a lockstep agent reports (uav_crowd_msgs; equality is tested)
STATE_IDLE, STATE_STOPPED = 0, 3


@dataclass(frozen=True)
class SignedEnvelope:
    uav_id: str
    seq: int
    payload: bytes
    signature: Optional[str]


def encode_payload(body: dict) -> bytes:
    return json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=True).encode()


def status_body(*, uav_id: str, episode: int, tick: int, cell, energy: float, payload: float,
                available: bool, task_id: Optional[str] = None) -> dict:
    """The signed body of a lockstep status (what /uav/status carries; the runner signs the same)."""
    body = {"kind": "status", "uav_id": uav_id, "episode": int(episode), "tick": int(tick),
            "cell": [int(cell[0]), int(cell[1])], "energy": float(energy),
            "payload": float(payload), "available": bool(available),
            "state": STATE_IDLE if available else STATE_STOPPED}
    if task_id:
        body["task_id"] = task_id
    return body


def outcome_body(*, uav_id: str, episode: int, tick: int, task_id: str, success: bool,
                 collision: bool, dropout: bool, steps: int, energy_used: float,
                 distance: float, handback: bool = False) -> dict:
    """The signed body of an outcome (what /uav/outcome carries); "handback" only when set
    (a task handed back unfinished, issue 29)."""
    body = {"kind": "outcome", "uav_id": uav_id, "episode": int(episode), "tick": int(tick),
            "task_id": task_id, "success": bool(success), "collision": bool(collision),
            "dropout": bool(dropout), "steps": int(steps), "energy_used": float(energy_used),
            "distance": float(distance)}
    if handback:
        body["handback"] = True
    return body


def decode_payload(payload: bytes) -> dict:
    """Parse a payload; NaN/inf survive parsing so the field checks can name them."""
    check_bytes("payload", payload, MAX_PAYLOAD_BYTES)
    try:
        body = json.loads(payload.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise Rejected(BAD_TYPE, "payload", f"not JSON: {exc.__class__.__name__}") from None
    if not isinstance(body, dict):
        raise Rejected(BAD_TYPE, "payload", "must be a JSON object")
    if body.get("kind") not in KINDS:
        raise Rejected(BAD_TYPE, "payload.kind", f"must be one of {KINDS}")
    if len(body) > 16:
        raise Rejected(OVERSIZED, "payload", f"{len(body)} keys exceeds 16")
    return body


class Participant:
    """UAV side: signs reports with its credential and a strictly increasing seq."""

    def __init__(self, credential: Credential, first_seq: int = 1):
        self.credential = credential
        self.uav_id = credential.uav_id
        self.seq = first_seq - 1

    def sign(self, body: dict, seq: Optional[int] = None) -> SignedEnvelope:
        """Sign any body (uav_id added); `seq` overrides the counter (tests of replay)."""
        if seq is None:
            self.seq += 1
            seq = self.seq
        payload = encode_payload({"uav_id": self.uav_id, **body})
        sig = sign_message(self.credential.message_key, self.uav_id, seq, payload)
        return SignedEnvelope(self.uav_id, seq, payload, sig)

    def status(self, cell, energy: float, payload: float, task_id: Optional[str] = None,
               available: bool = True) -> SignedEnvelope:
        """cell (x, y); energy normalized 0..1; payload carried now; current task if any."""
        body = {"kind": "status", "cell": list(cell), "energy": energy, "payload": payload,
                "available": available}
        if task_id is not None:
            body["task_id"] = task_id
        return self.sign(body)

    def heartbeat(self) -> SignedEnvelope:
        return self.sign({"kind": "heartbeat"})

    def outcome(self, task_id: str, success: bool, collision: bool = False) -> SignedEnvelope:
        return self.sign({"kind": "outcome", "task_id": task_id, "success": success,
                          "collision": collision})

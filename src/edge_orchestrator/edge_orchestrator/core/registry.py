"""UAV registry: profiles, credentials, live status and reliability (rep_i).

A UAV registers with a profile and the token the operator issued it. After that, only
reports signed with its message key, with a fresh sequence number and a payload that
names the same uav_id, are accepted (`authenticate`). Nothing is mutated until every
check has passed, and the caller commits the seq with `commit_seq` after its own checks.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Optional

from .credentials import CredentialAuthority, verify_message
from .messages import SignedEnvelope, decode_payload
from .validation import (DUPLICATE_ID, ID_MISMATCH, UNKNOWN_UAV, CAPACITY, BAD_TYPE, Rejected,
                         check_id, check_real, check_time)


class OwnerKind(str, Enum):
    INDIVIDUAL = "individual"
    ENTERPRISE = "enterprise"
    PUBLIC = "public"


class Availability(str, Enum):
    IDLE = "idle"          # registered, can take a task
    BUSY = "busy"          # holds a task
    UNAVAILABLE = "unavailable"  # says it cannot fly now
    DROPPED = "dropped"    # heartbeat deadline missed


@dataclass(frozen=True)
class UavProfile:
    """owner_kind; payload_capacity (kg); energy_capacity (straight-move energy units on
    a full battery, so one move drains 1/energy_capacity normalized); rep_prior in [0, 1]."""
    owner_kind: OwnerKind = OwnerKind.INDIVIDUAL
    payload_capacity: float = 1.0
    energy_capacity: float = 200.0
    rep_prior: float = 0.5

    def validated(self) -> "UavProfile":
        try:
            kind = OwnerKind(self.owner_kind)
        except ValueError:
            raise Rejected(BAD_TYPE, "profile.owner_kind",
                           f"must be one of {[k.value for k in OwnerKind]}") from None
        check_real("profile.payload_capacity", self.payload_capacity, 0.0, 1e4)
        check_real("profile.energy_capacity", self.energy_capacity, 0.0, 1e7, lo_open=True)
        check_real("profile.rep_prior", self.rep_prior, 0.0, 1.0)
        return UavProfile(kind, float(self.payload_capacity), float(self.energy_capacity),
                          float(self.rep_prior))


@dataclass
class UavStatus:
    """cell (x, y) or None before the first report; energy normalized 0..1; payload now."""
    cell: Optional[tuple[int, int]] = None
    energy: float = 1.0
    payload: float = 0.0
    availability: Availability = Availability.IDLE
    rep: float = 0.5
    last_heard: float = 0.0


@dataclass
class UavRecord:
    uav_id: str
    profile: UavProfile
    status: UavStatus
    registered_at: float
    message_key: bytes = field(repr=False, default=b"")
    last_seq: int = -1
    task_id: Optional[str] = None
    outcomes: int = 0    # settled outcomes over all its registrations (DispatchParams.gate_after)


class Registry:
    """Registered UAVs by id; authentication of their signed reports."""

    def __init__(self, authority: CredentialAuthority, max_uavs: int = 1000):
        self.authority = authority
        self.max_uavs = max_uavs
        self.uavs: dict[str, UavRecord] = {}

    def register(self, uav_id: str, profile: UavProfile, token: object, now: float,
                 rejoin: bool = False, rep: Optional[float] = None, outcomes: int = 0) -> UavRecord:
        """Add a UAV whose token verifies for uav_id; rep starts at profile.rep_prior.

        rejoin: a UAV already registered may register again (a campaign's next episode): its
        new token's key, declared profile and a fresh status replace the old ones, but its
        learned rep is kept (the prior counts only on first registration). rep: the rep a new
        record starts from instead of the prior, outcomes: its settled outcomes so far (a campaign
        resumed from its ledger)."""
        check_id("uav_id", uav_id)
        now = check_time("now", now)
        if not isinstance(profile, UavProfile):
            raise Rejected(BAD_TYPE, "profile", "must be a UavProfile")
        profile = profile.validated()
        old = self.uavs.get(uav_id)
        if old is not None and not rejoin:
            raise Rejected(DUPLICATE_ID, "uav_id", f"{uav_id!r} already registered")
        if old is None and len(self.uavs) >= self.max_uavs:
            raise Rejected(CAPACITY, "uav_id", f"registry full ({self.max_uavs})")
        key = self.authority.verify_token(token, uav_id)
        if old is not None:
            rep, outcomes = old.status.rep, old.outcomes
        elif rep is None:
            rep = profile.rep_prior
        rec = UavRecord(uav_id, profile, UavStatus(rep=rep, last_heard=now), now, key,
                        outcomes=int(outcomes))
        self.uavs[uav_id] = rec
        return rec

    def get(self, uav_id: object) -> UavRecord:
        if not isinstance(uav_id, str) or uav_id not in self.uavs:
            shown = uav_id if isinstance(uav_id, str) and len(uav_id) <= 64 else "<id>"
            raise Rejected(UNKNOWN_UAV, "uav_id", f"{shown!r} is not registered")
        return self.uavs[uav_id]

    def authenticate(self, env: SignedEnvelope) -> tuple[UavRecord, int, dict]:
        """Check an envelope (known id, signed, fresh seq, payload names the same id).

        Returns (record, seq, payload body); commits nothing."""
        if not isinstance(env, SignedEnvelope):
            raise Rejected(BAD_TYPE, "envelope", "must be a SignedEnvelope")
        rec = self.get(check_id("uav_id", env.uav_id))
        seq = verify_message(rec.message_key, rec.uav_id, env.seq, env.payload, env.signature,
                             rec.last_seq)
        body = decode_payload(env.payload)
        if body.get("uav_id") != rec.uav_id:
            raise Rejected(ID_MISMATCH, "payload.uav_id", "differs from the envelope's uav_id")
        return rec, seq, body

    @staticmethod
    def commit_seq(rec: UavRecord, seq: int, now: float) -> None:
        rec.last_seq = seq
        rec.status.last_heard = now

"""Seal and check messages: the one decision every receiver makes before a message has effect.

Check order (the first failing one is the reason, counted): unsigned, unknown_signer,
not_permitted (policy rule and, but for a reply, binding), bad_field (non-finite/oversized, framing.canonical),
bad_signature, replayed (seq not above the last accepted of that signer on that name),
stale (sealed before this guard was made, or more than the rule's max_age_s ago: a sequence
is the wall clock's microseconds at sealing, or one more than the last when that is later;
so a recording of an earlier launch under the same keystore is refused from the first message),
rate_limited (token bucket per signer and name, after the signature so a forger cannot spend
an honest sender's budget). A check never raises.
On a "uav_mac" name (policy.py) what a UAV sends is authenticated by HMAC-SHA256 under its MAC
key instead of Ed25519 (one verify was most of the world's per-action cost); the signer binding
and every other check are the same, and a UAV holds only its own MAC key.
On a "uav_tags" name (the world's tick, the orchestrator's assignments) a UAV that finds its own
tag checks that instead of the signature (tags.py); every other receiver checks the signature.
"""
from __future__ import annotations

import collections
import threading
import time
from dataclasses import dataclass
from typing import Mapping, Optional

from uav_crowd_common import names
from uav_crowd_common.security import keys, tags
from uav_crowd_common.security.framing import BadField, canonical, first_seq, next_seq, signed_bytes
from uav_crowd_common.security.keystore import Directory, Identity, Keystore
from uav_crowd_common.security.policy import UAV_MAC, Policy
from uav_crowd_common.security.verdicts import SharedVerdicts

UNSIGNED, UNKNOWN_SIGNER, NOT_PERMITTED = "unsigned", "unknown_signer", "not_permitted"
BAD_FIELD, BAD_SIGNATURE, REPLAYED = "bad_field", "bad_signature", "replayed"
STALE, RATE_LIMITED, FOREIGN_ENDPOINT = "stale", "rate_limited", "foreign_endpoint"
OUT_OF_RANGE, OVERSIZED = "out_of_range", "oversized"   # a field outside its limits (limits.py)
REASONS = (UNSIGNED, UNKNOWN_SIGNER, NOT_PERMITTED, BAD_FIELD, BAD_SIGNATURE, REPLAYED, STALE,
           RATE_LIMITED, FOREIGN_ENDPOINT, OUT_OF_RANGE, OVERSIZED)
# which list of a rule names who may send it
PUBLISH, REQUEST, SERVE = "publish", "request", "serve"


@dataclass(frozen=True)
class Refusal:
    reason: str
    text: str


_TAG_HOLDS = object()   # the receiver's own tag verified (Guard._tag)


def _field(msg, path: str):
    for part in path.split("."):
        msg = getattr(msg, part)
    return msg


# one Ed25519 verdict per process for a shared object, under the same seal, bound bytes,
# finiteness rule and signer public key; policy, binding, replay, staleness and rate stay each
# guard's own
VERDICTS = SharedVerdicts()
# one digest per process of a shared tagged object's signed bytes: each agent of a container
# checks its own tag over it
DIGESTS = SharedVerdicts()


class Guard:
    """One participant's signer and verifier. `identity` None: it can check but not seal."""

    def __init__(self, identity: Optional[Identity], directory: Directory, policy: Policy,
                 clock=time.monotonic, mac_keys: Mapping[str, bytes] = None,
                 tag_keys: Mapping[str, bytes] = None):
        self.identity, self.directory, self.policy, self._clock = identity, directory, policy, clock
        self._mac_keys = dict(mac_keys or {})          # uav id -> MAC key (never printed)
        self._tag_keys = dict(tag_keys or {})          # peer -> pair key of tags (never printed)
        self._tag_uavs = {p: k for p, k in self._tag_keys.items() if directory.roles.get(p) == "uav"}
        self.counts = collections.Counter(dict.fromkeys(REASONS, 0))
        self.by_name = collections.Counter()          # (name, reason) -> n
        self._next = collections.Counter()            # name -> last seq sealed
        self._last: dict = {}                         # (signer, name) -> last accepted seq
        self._born = first_seq()                      # nothing sealed before this is fresh
        self._bucket: dict = {}                       # (signer, name) -> (tokens, time)
        self._lock = threading.Lock()                 # a multi-threaded executor (the planner)
        self._public_hex: dict = {}                   # signer -> its public key (VERDICTS' key)

    @classmethod
    def of(cls, keystore: Keystore, clock=time.monotonic) -> "Guard":
        """The guard of a keystore's enclave: its identity, the directory, the policy, MAC keys."""
        return cls(keystore.identity(), keystore.directory(), keystore.policy(), clock,
                   keystore.mac_keys(), keystore.tag_keys())

    def _by_mac(self, name: str, signer: str, side: str) -> bool:
        """Whether what `signer` sends on `name` (side) carries a MAC rather than Ed25519."""
        rule = self.policy.rule(name)
        return (rule is not None and rule.scheme == UAV_MAC and side != SERVE
                and self.directory.roles.get(signer) == "uav")

    # ---- sending ----------------------------------------------------------------------------
    def seal(self, name: str, msg, bound: bytes = b"", side: str = PUBLISH) -> tuple:
        """(signer, seq, signature) for msg sent on `name` (a topic's publish or a service's
        request/serve side); `bound`: bytes the signature also covers (a reply's request)."""
        return self.seal_tagged(name, msg, bound, side)[:3]

    def seal_tagged(self, name: str, msg, bound: bytes = b"", side: str = PUBLISH) -> tuple:
        """seal's (signer, seq, signature) and the per-UAV tags (ids, bytes) of a "uav_tags"
        name, ((), b"") on any other."""
        with self._lock:
            seq = next_seq(self._next[name])
            self._next[name] = seq
        me = self.identity.id
        data = signed_bytes(me, seq, self._payload(name, msg, bound, finite=False))
        if self._by_mac(name, me, side):
            if me not in self._mac_keys:
                raise ValueError(f"keystore: {name} is sealed by MAC but enclave {me} has no MAC key")
            return me, seq, keys.mac(self._mac_keys[me], data), (), b""
        rule = self.policy.rule(name)
        tag_for, tag_bytes = (tags.make(self._tag_uavs, data) if rule is not None and rule.uav_tags
                              and side == PUBLISH and self._tag_uavs else ((), b""))
        return me, seq, keys.sign(self.identity.key, data), tag_for, tag_bytes

    @staticmethod
    def _payload(name: str, msg, bound: bytes, finite: bool) -> bytes:
        return name.encode() + b"\n" + canonical(msg, finite) + bound

    # ---- receiving --------------------------------------------------------------------------
    def check(self, name: str, msg, signer, seq, signature, side: str = PUBLISH,
              bound: bytes = b"", fields=None, tag_for=(), tag_bytes=b"") -> Optional[Refusal]:
        """None when msg may have effect; else the counted Refusal. fields: () -> the Refusal
        of a field outside its limits (field_limits), asked after the signature and before the
        sequence is taken, so a sender's refused message never makes its next one a replay.
        tag_for, tag_bytes: a "uav_tags" message's tags (tags.py)."""
        try:
            with self._lock:
                refusal = self._check(name, msg, signer, seq, signature, side, bound, fields,
                                      (tag_for, tag_bytes))
        except Exception as exc:   # a malformed message object: refused, never raised
            refusal = Refusal(BAD_FIELD, f"{type(exc).__name__}: {exc}")
        if refusal is not None:
            self.count(name, refusal.reason)
        return refusal

    def count(self, name: str, reason: str) -> None:
        with self._lock:
            self.counts[reason] += 1
            self.by_name[(name, reason)] += 1

    def _check(self, name, msg, signer, seq, signature, side, bound, fields, tagged) -> Optional[Refusal]:
        if not signer or not signature:
            return Refusal(UNSIGNED, f"{name}: no seal")
        public = self.directory.public.get(signer)
        if public is None:
            return Refusal(UNKNOWN_SIGNER, f"{name}: signer {str(signer)[:64]!r} is not in the keystore")
        rule = self.policy.rule(name)
        role = self.directory.roles.get(signer, "")
        if rule is None or not self.policy.matches(getattr(rule, side), signer, role):
            return Refusal(NOT_PERMITTED, f"{name}: {signer} may not {side}")
        if rule.bind and side != SERVE and _field(msg, rule.bind) != signer:   # a reply names no sender
            return Refusal(NOT_PERMITTED, f"{name}: {signer} signed for {rule.bind} "
                                          f"{str(_field(msg, rule.bind))[:64]!r}")
        by_tag = (self._tag(name, msg, signer, seq, bound, rule, *tagged)
                  if rule.uav_tags and side == PUBLISH and signer in self._tag_keys else None)
        if by_tag is None:   # no tag for this receiver: the signature decides
            refusal = self._signature(name, msg, signer, seq, signature, side, bound, rule, public)
        else:
            refusal = None if by_tag is _TAG_HOLDS else by_tag
        if refusal is None and fields is not None:
            refusal = fields()
        return refusal or self._fresh(name, signer, int(seq), rule, limit=True)

    def _signed(self, name, msg, signer, seq, bound, rule):
        """The bytes signer's seal covers, or the BAD_FIELD Refusal of msg's encoding."""
        try:
            return signed_bytes(signer, int(seq), self._payload(name, msg, bound, rule.finite))
        except BadField as err:
            return Refusal(BAD_FIELD, f"{name}: {err}")

    def _tag(self, name, msg, signer, seq, bound, rule, tag_for, tag_bytes):
        """_TAG_HOLDS, a Refusal, or None when msg carries no tag for this receiver."""
        me = self.identity.id if self.identity is not None else ""
        if len(tag_for) > names.MAX_UAVS:   # before a scan of it
            return Refusal(OVERSIZED, f"{name}: {len(tag_for)} tags exceed {names.MAX_UAVS}")
        if me not in tag_for:
            return None
        key = (signer, int(seq), bound, rule.finite)
        d = DIGESTS.kept(name, msg, key)
        if d is None:
            data = self._signed(name, msg, signer, seq, bound, rule)
            if isinstance(data, Refusal):
                return data
            d = tags.digest(data)
            DIGESTS.keep(name, msg, key, d)
        if not tags.check(self._tag_keys[signer], me, tag_for, tag_bytes, d):
            return Refusal(BAD_SIGNATURE, f"{name}: the tag of {signer} for {me} does not verify")
        return _TAG_HOLDS

    def _signature(self, name, msg, signer, seq, signature, side, bound, rule, public) -> Optional[Refusal]:
        by_mac = self._by_mac(name, signer, side)
        if not by_mac:
            if signer not in self._public_hex:
                self._public_hex[signer] = keys.public_hex(public)
            verdict = (signer, int(seq), signature, bound, rule.finite, self._public_hex[signer])
            if VERDICTS.holds(name, msg, verdict):
                return None
        data = self._signed(name, msg, signer, seq, bound, rule)
        if isinstance(data, Refusal):
            return data
        if by_mac:
            key = self._mac_keys.get(signer)
            if key is None:
                return Refusal(UNKNOWN_SIGNER, f"{name}: this enclave holds no MAC key of {signer}")
            ok = keys.verify_mac(key, signature, data)
        else:
            ok = keys.verify(public, signature, data)
        if not ok:
            return Refusal(BAD_SIGNATURE, f"{name}: signature of {signer} does not verify")
        if not by_mac:
            VERDICTS.keep(name, msg, verdict)
        return None

    def _fresh(self, name: str, signer: str, seq: int, rule, limit: bool) -> Optional[Refusal]:
        key = (signer, name)
        if seq <= self._last.get(key, 0):
            return Refusal(REPLAYED, f"{name}: seq {seq} of {signer} <= {self._last[key]}")
        if seq < max(self._born, first_seq() - int(rule.max_age_s * 1e6)):
            return Refusal(STALE, f"{name}: sent by {signer} {(first_seq() - seq) / 1e6:.1f} s ago")
        if limit and not self._take(key, rule):
            return Refusal(RATE_LIMITED, f"{name}: {signer} above {rule.rate_hz:g}/s")
        self._last[key] = seq
        return None

    def fresh(self, name: str, signer: str, seq: int) -> Optional[Refusal]:
        """The replayed/stale checks of a message authenticated elsewhere (a UAV's HMAC
        report, its sequence time-based as a seal's); None records seq as the latest."""
        with self._lock:
            refusal = self._fresh(name, signer, int(seq), self.policy.rule(name), limit=False)
        if refusal is not None:
            self.count(name, refusal.reason)
        return refusal

    def _take(self, key, rule) -> bool:
        now = self._clock()
        tokens, then = self._bucket.get(key, (rule.burst, now))
        tokens = min(rule.burst, tokens + (now - then) * rule.rate_hz)
        if tokens < 1.0:
            self._bucket[key] = (tokens, now)
            return False
        self._bucket[key] = (tokens - 1.0, now)
        return True

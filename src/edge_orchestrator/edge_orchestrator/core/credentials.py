"""HMAC-SHA256 credentials and signed messages: the application-level guard.

DDS-Security is not in these wheels, so participants prove who they are here.
- The operator's secret comes from `UAV_CROWD_SECRET_FILE` (a file path) or
  `UAV_CROWD_SECRET` (the value), never from the repository; the demo calls
  `make_throwaway_secret()`.
- A token binds (uav_id, issued_at, nonce) under HMAC(secret). Registration needs it.
- Each UAV gets a message key derived from the secret and its token nonce; status,
  heartbeat and outcome reports carry (uav_id, seq, payload, signature) with
  signature = HMAC(key, len(uav_id) | uav_id | seq | payload). The verifier keeps the
  last accepted seq per UAV, so a replayed or older seq is refused.
All comparisons use hmac.compare_digest (constant time).

Secrets and nonces come from the `secrets` module, deliberately not from a seeded
generator: they must be unpredictable and never influence a dispatch result.
"""
from __future__ import annotations

import hashlib
import hmac
import os
import secrets
from dataclasses import dataclass
from typing import Mapping, Optional

from uav_crowd_common.security.framing import signed_bytes

from .validation import (BAD_SIGNATURE, BAD_TOKEN, ID_MISMATCH, REPLAYED, UNSIGNED,
                         Rejected, check_bytes, check_id, check_int)

SECRET_ENV = "UAV_CROWD_SECRET"
SECRET_FILE_ENV = "UAV_CROWD_SECRET_FILE"
MIN_SECRET_BYTES = 16
MAX_SEQ = 2**63 - 1
_TOKEN_PREFIX = "v1"


def load_secret(path: Optional[str] = None, env: Optional[Mapping[str, str]] = None) -> bytes:
    """The operator secret: `path`, else $UAV_CROWD_SECRET_FILE, else $UAV_CROWD_SECRET."""
    env = os.environ if env is None else env
    path = path or env.get(SECRET_FILE_ENV)
    if path:
        with open(path, "rb") as fh:
            secret = fh.read().strip()
    elif env.get(SECRET_ENV):
        secret = env[SECRET_ENV].encode()
    else:
        raise ValueError(f"no secret: set {SECRET_FILE_ENV} (a file) or {SECRET_ENV}")
    if len(secret) < MIN_SECRET_BYTES:
        raise ValueError(f"secret must be at least {MIN_SECRET_BYTES} bytes, got {len(secret)}")
    return secret


def make_throwaway_secret() -> bytes:
    """A fresh random 32-byte secret for demos and tests (never stored)."""
    return secrets.token_hex(32).encode()


@dataclass(frozen=True)
class Credential:
    """What the operator hands a UAV: its token (for registration) and message key."""
    uav_id: str
    issued_at: float
    nonce: str
    token: str
    message_key: bytes


def _mac(key: bytes, data: bytes) -> str:
    return hmac.new(key, data, hashlib.sha256).hexdigest()


def sign_message(message_key: bytes, uav_id: str, seq: int, payload: bytes) -> str:
    """Signature of a report: HMAC-SHA256(key, uav_id | seq | payload), hex; the framing is
    the seals' (uav_crowd_common.security.framing.signed_bytes)."""
    return _mac(message_key, signed_bytes(uav_id, seq, payload))


class CredentialAuthority:
    """Issues and checks tokens and message signatures under one operator secret."""

    def __init__(self, secret: bytes):
        if not isinstance(secret, (bytes, bytearray)) or len(secret) < MIN_SECRET_BYTES:
            raise ValueError(f"secret must be >= {MIN_SECRET_BYTES} bytes")
        self._secret = bytes(secret)

    def _token_mac(self, uav_id: str, issued_at: str, nonce: str) -> str:
        return _mac(self._secret, f"token|{_TOKEN_PREFIX}|{uav_id}|{issued_at}|{nonce}".encode())

    def _derive_key(self, uav_id: str, nonce: str) -> bytes:
        return hmac.new(self._secret, f"msgkey|{uav_id}|{nonce}".encode(), hashlib.sha256).digest()

    def bind(self, campaign_id: str) -> str:
        """A campaign's name bound to this operator secret: the node's campaign ledger starts
        from its genesis, so a ledger written under another secret is refused at line 1, as
        another campaign's is (core.ledger.campaign_genesis)."""
        return _mac(self._secret, f"campaign|{campaign_id}".encode())[:32]

    def issue(self, uav_id: str, issued_at: float, nonce: Optional[str] = None) -> Credential:
        """A token bound to uav_id, issue time and a nonce, plus its message key."""
        check_id("uav_id", uav_id)
        nonce = nonce if nonce is not None else secrets.token_hex(8)
        check_id("nonce", nonce)
        ts = repr(float(issued_at))
        token = "|".join((_TOKEN_PREFIX, uav_id, ts, nonce, self._token_mac(uav_id, ts, nonce)))
        return Credential(uav_id, float(issued_at), nonce, token, self._derive_key(uav_id, nonce))

    def verify_token(self, token: object, uav_id: str) -> bytes:
        """Check a token belongs to uav_id; return that UAV's message key."""
        if token is None or token == "":
            raise Rejected(UNSIGNED, "token", "missing")
        if not isinstance(token, str) or len(token) > 512:
            raise Rejected(BAD_TOKEN, "token", "must be a str of <= 512 chars")
        parts = token.split("|")
        if len(parts) != 5 or parts[0] != _TOKEN_PREFIX:
            raise Rejected(BAD_TOKEN, "token", "malformed")
        _, tok_id, ts, nonce, mac = parts
        if not hmac.compare_digest(mac.encode(), self._token_mac(tok_id, ts, nonce).encode()):
            raise Rejected(BAD_TOKEN, "token", "signature does not verify")
        if not hmac.compare_digest(tok_id.encode(), uav_id.encode()):
            raise Rejected(ID_MISMATCH, "token", f"issued to {tok_id!r}, presented by {uav_id!r}")
        return self._derive_key(tok_id, nonce)


def verify_message(message_key: bytes, uav_id: str, seq: object, payload: object,
                   signature: object, last_seq: int) -> int:
    """Check a signed report without changing anything; return its seq.

    Order: unsigned -> malformed -> bad signature -> replayed (seq <= last_seq)."""
    if signature is None or signature == "":
        raise Rejected(UNSIGNED, "signature", "missing")
    if not isinstance(signature, str) or len(signature) != 64:
        raise Rejected(BAD_SIGNATURE, "signature", "must be 64 hex chars")
    seq = check_int("seq", seq, 0, MAX_SEQ)
    payload = check_bytes("payload", payload)
    expected = sign_message(message_key, uav_id, seq, payload)
    if not hmac.compare_digest(signature.encode(), expected.encode()):
        raise Rejected(BAD_SIGNATURE, "signature", "does not verify for this uav_id/seq/payload")
    if seq <= last_seq:
        raise Rejected(REPLAYED, "seq", f"{seq} <= last accepted {last_seq}")
    return seq


__all__ = ["SECRET_ENV", "SECRET_FILE_ENV", "Credential", "CredentialAuthority", "load_secret",
           "make_throwaway_secret", "sign_message", "verify_message"]

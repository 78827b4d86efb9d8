"""What a signature covers: one framing for every signed thing in the project.

`signed_bytes(signer, seq, payload)` is the byte string both the UAVs' HMAC reports
(edge_orchestrator.core.credentials) and the Ed25519 seals sign. `canonical(msg)` is the
payload of a sealed ROS message: compact JSON of every field but the seal, in declaration
order, walked generically (any rosidl message object: `get_fields_and_field_types`), with the
checks every inbound field gets on the way (finite floats, bounded strings and sequences).
"""
from __future__ import annotations

import json
import math
import struct
import time

SEAL_FIELD = "seal"
MAX_STRING = 256          # chars of any string field of a sealed message
MAX_ITEMS = 65536         # elements of any sequence field


class BadField(ValueError):
    """A field no honest sender produces (non-finite, oversized); names the field."""

    def __init__(self, field: str, why: str):
        super().__init__(f"{field}: {why}")
        self.field = field


def first_seq() -> int:
    """A sender's first sequence number: microseconds of the wall clock, so a restarted sender
    (or a replay of an earlier run) never reuses one its receivers accepted."""
    return time.time_ns() // 1000


def signed_bytes(signer: str, seq: int, payload: bytes) -> bytes:
    """len(signer) | signer | seq | payload: the id is length-prefixed so the boundary
    between id and payload cannot be shifted."""
    sid = signer.encode()
    return struct.pack(">I", len(sid)) + sid + struct.pack(">Q", seq) + payload


_FIELDS: dict = {}


def _fields(cls) -> tuple:
    names = _FIELDS.get(cls)
    if names is None:
        names = tuple(f for f in cls.get_fields_and_field_types() if f != SEAL_FIELD)
        _FIELDS[cls] = names
    return names


def _plain(value, path: str, finite: bool):
    if hasattr(value, "get_fields_and_field_types"):
        return [_plain(getattr(value, f), f"{path}.{f}", finite) for f in _fields(type(value))]
    if isinstance(value, float):
        if finite and not math.isfinite(value):
            raise BadField(path, f"{value} is not finite")
        return value
    if isinstance(value, (bool, int)):
        return value
    if isinstance(value, str):
        if len(value) > MAX_STRING:
            raise BadField(path, f"{len(value)} chars exceeds {MAX_STRING}")
        return value
    if isinstance(value, (bytes, bytearray)):
        return value.hex()
    if hasattr(value, "tolist"):   # numpy (fixed arrays) and array.array (numeric sequences)
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        if len(value) > MAX_ITEMS:
            raise BadField(path, f"{len(value)} items exceeds {MAX_ITEMS}")
        return [_plain(v, f"{path}[]", finite) for v in value]
    raise BadField(path, f"unexpected type {type(value).__name__}")


def canonical(msg, finite: bool = True) -> bytes:
    """The bytes a sealed message is signed over (its seal excluded); raises BadField."""
    body = [type(msg).__name__, _plain(msg, type(msg).__name__, finite)]
    return json.dumps(body, separators=(",", ":"), allow_nan=True).encode()

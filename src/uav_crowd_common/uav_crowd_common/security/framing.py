"""What a signature covers: one framing for every signed thing in the project.

`signed_bytes(signer, seq, payload)` is the byte string both the UAVs' HMAC reports
(edge_orchestrator.core.credentials) and the Ed25519 seals sign. `canonical(msg)` is the
payload of a sealed ROS message: compact JSON of every field but the seal, in declaration
order, walked generically (any rosidl message object: `get_fields_and_field_types`), with the
checks every inbound message gets on the way (finite floats, bounded size).
"""
from __future__ import annotations

import json
import operator
import struct
import time

SEAL_FIELD = "seal"
MAX_BYTES = 1 << 20       # canonical encoding of any one sealed message


class BadField(ValueError):
    """A field no honest sender produces (non-finite, oversized); names the field."""

    def __init__(self, field: str, why: str):
        super().__init__(f"{field}: {why}")
        self.field = field


def first_seq() -> int:
    """A sender's first sequence number: microseconds of the wall clock, so a restarted sender
    (or a replay of an earlier run) never reuses one its receivers accepted."""
    return time.time_ns() // 1000


def next_seq(last: int) -> int:
    """The sequence after `last`: the wall clock's microseconds, or one more than last."""
    return max(last + 1, first_seq())


def signed_bytes(signer: str, seq: int, payload: bytes) -> bytes:
    """len(signer) | signer | seq | payload: the id is length-prefixed so the boundary
    between id and payload cannot be shifted."""
    sid = signer.encode()
    return struct.pack(">I", len(sid)) + sid + struct.pack(">Q", seq) + payload


_FIELDS: dict = {}


def _fields(cls):
    """A C-level getter of cls's fields but the seal, in declaration order: it reads the
    rosidl slots (`_<field>`) directly, not through the generated Python properties."""
    get = _FIELDS.get(cls)
    if get is None:
        names = [f"_{f}" for f in cls.get_fields_and_field_types() if f != SEAL_FIELD]
        one = operator.attrgetter(*names) if names else (lambda _: ())
        get = (lambda m: (one(m),)) if len(names) == 1 else one
        _FIELDS[cls] = get
    return get


def _plain(value):
    """json's hook for what it cannot encode itself (called from its C encoder: fast)."""
    get = _FIELDS.get(type(value))
    if get is not None or hasattr(value, "get_fields_and_field_types"):
        return (get or _fields(type(value)))(value)
    if hasattr(value, "tolist"):   # numpy (fixed arrays) and array.array (numeric sequences)
        return value.tolist()
    if isinstance(value, (bytes, bytearray)):
        return value.hex()
    raise TypeError(f"unexpected type {type(value).__name__}")


# one encoder each, made once: json.dumps with options builds a new encoder per call
_ENCODERS = {finite: json.JSONEncoder(default=_plain, separators=(",", ":"), allow_nan=not finite,
                                      check_circular=False) for finite in (True, False)}


def canonical(msg, finite: bool = True) -> bytes:
    """The bytes a sealed message is signed over (its seal excluded); raises BadField."""
    name = type(msg).__name__
    try:
        text = _ENCODERS[finite].encode([name, msg])
    except ValueError:
        raise BadField(name, "a float field is NaN or inf") from None
    except TypeError as err:
        raise BadField(name, str(err)) from None
    if len(text) > MAX_BYTES:
        raise BadField(name, f"{len(text)} bytes exceeds {MAX_BYTES}")
    return text.encode()

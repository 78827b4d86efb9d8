"""Input checks for everything a participant or a service sends the orchestrator.

Every check raises `Rejected`, a ValueError that carries a machine-readable `reason`
(the key of the rejection counter) and the `field` at fault. Checks never mutate;
callers run all of them before touching state, so a rejected input leaves state unchanged.
"""
from __future__ import annotations

import math
from typing import Any, Sequence

from uav_crowd_common.security.limits import ID_RE, MAX_ID_LEN   # the id form of every message

# Reasons: the keys of the orchestrator's rejection counter.
NON_FINITE = "non_finite"
OUT_OF_RANGE = "out_of_range"
OVERSIZED = "oversized"
BAD_TYPE = "bad_type"
UNKNOWN_UAV = "unknown_uav"
UNKNOWN_TASK = "unknown_task"
NOT_ASSIGNED = "not_assigned"
DUPLICATE_ID = "duplicate_id"
UNSIGNED = "unsigned"
BAD_SIGNATURE = "bad_signature"
REPLAYED = "replayed"
ID_MISMATCH = "id_mismatch"
BAD_TOKEN = "bad_token"
ILLEGAL_TRANSITION = "illegal_transition"
DROPPED = "dropped"
CAPACITY = "capacity"

MAX_PAYLOAD_BYTES = 4096


class Rejected(ValueError):
    """An input refused with a reason code (counter key) and the offending field."""

    def __init__(self, reason: str, field: str, message: str):
        super().__init__(f"{field}: {message} [{reason}]")
        self.reason = reason
        self.field = field
        self.message = message


def check_id(field: str, value: Any, max_len: int = MAX_ID_LEN) -> str:
    """An identifier: a str of 1..max_len chars from [A-Za-z0-9_.:-]."""
    if not isinstance(value, str):
        raise Rejected(BAD_TYPE, field, f"must be a str, got {type(value).__name__}")
    if len(value) > max_len:
        raise Rejected(OVERSIZED, field, f"length {len(value)} exceeds {max_len}")
    if not value or not ID_RE.fullmatch(value):
        raise Rejected(OUT_OF_RANGE, field, "must be 1 or more chars of [A-Za-z0-9_.:-]")
    return value


def check_real(field: str, value: Any, lo: float, hi: float,
               lo_open: bool = False, hi_open: bool = False) -> float:
    """A finite real number in [lo, hi] (or open at either end)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise Rejected(BAD_TYPE, field, f"must be a number, got {type(value).__name__}")
    x = float(value)
    if not math.isfinite(x):
        raise Rejected(NON_FINITE, field, f"must be finite, got {x!r}")
    below = x <= lo if lo_open else x < lo
    above = x >= hi if hi_open else x > hi
    if below or above:
        lb, hb = ("(" if lo_open else "["), (")" if hi_open else "]")
        raise Rejected(OUT_OF_RANGE, field, f"must be in {lb}{lo}, {hi}{hb}, got {x!r}")
    return x


def check_int(field: str, value: Any, lo: int, hi: int) -> int:
    """An integer in [lo, hi] (bools refused)."""
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and not math.isfinite(value):
            raise Rejected(NON_FINITE, field, f"must be finite, got {value!r}")
        raise Rejected(BAD_TYPE, field, f"must be an int, got {type(value).__name__}")
    if not lo <= value <= hi:
        raise Rejected(OUT_OF_RANGE, field, f"must be in [{lo}, {hi}], got {value}")
    return int(value)


def check_bool(field: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise Rejected(BAD_TYPE, field, f"must be a bool, got {type(value).__name__}")
    return value


def check_cell(field: str, value: Any, grid_size: int) -> tuple[int, int]:
    """A cell (x, y): a 2-sequence of ints with 0 <= x, y < grid_size."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
        raise Rejected(BAD_TYPE, field, "must be a 2-sequence (x, y)")
    if len(value) != 2:
        reason = OVERSIZED if len(value) > 2 else BAD_TYPE
        raise Rejected(reason, field, f"must have 2 items, got {len(value)}")
    x = check_int(f"{field}.x", value[0], 0, grid_size - 1)
    y = check_int(f"{field}.y", value[1], 0, grid_size - 1)
    return (x, y)


def check_time(field: str, value: Any) -> float:
    """A clock time (steps or seconds): finite and >= 0."""
    return check_real(field, value, 0.0, 1e12)


def check_bytes(field: str, value: Any, max_len: int = MAX_PAYLOAD_BYTES) -> bytes:
    if not isinstance(value, (bytes, bytearray)):
        raise Rejected(BAD_TYPE, field, f"must be bytes, got {type(value).__name__}")
    if len(value) > max_len:
        raise Rejected(OVERSIZED, field, f"{len(value)} bytes exceeds {max_len}")
    return bytes(value)


def check_keys(field: str, obj: Any, required: Sequence[str], optional: Sequence[str] = ()) -> dict:
    """A dict with exactly the required keys and possibly some optional ones."""
    if not isinstance(obj, dict):
        raise Rejected(BAD_TYPE, field, "must be a JSON object")
    missing = [k for k in required if k not in obj]
    if missing:
        raise Rejected(BAD_TYPE, field, f"missing keys {missing}")
    extra = [k for k in obj if k not in required and k not in optional]
    if extra:
        raise Rejected(OVERSIZED, field, f"unexpected keys {sorted(map(str, extra))[:5]}")
    return obj

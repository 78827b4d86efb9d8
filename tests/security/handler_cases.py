"""Arbitrary ROS messages for the handler property tests, and the verdict each should get.

`messages(T)` draws any instance of message type T: strings empty, of the id form, of any
unicode or too long; floats NaN, inf or huge; integers over their type's whole range;
arrays empty, short, or thousands of items. `expected(...)` is what a receiver must decide for
a message sealed by its permitted sender (admit, or the reason of its first bad field).
"""
from __future__ import annotations

import importlib

from hypothesis import strategies as st

from uav_crowd_common.security import limits
from uav_crowd_common.security.framing import BadField, canonical
from uav_crowd_common.security.guard import BAD_FIELD

_INTS = {"octet": (0, 255), "uint8": (0, 255), "int8": (-128, 127), "uint16": (0, 2**16 - 1),
         "int16": (-2**15, 2**15 - 1), "uint32": (0, 2**32 - 1), "int32": (-2**31, 2**31 - 1),
         "uint64": (0, 2**64 - 1), "int64": (-2**63, 2**63 - 1)}
STRINGS = st.one_of(st.sampled_from(["", "uav_0", "uav_1", "task0", "proposed", "world", "x" * 65]),
                    st.text(max_size=40))
FLOATS = st.one_of(st.floats(0.0, 2.0), st.floats(allow_nan=True, allow_infinity=True))
LONG = 4097   # above every array bound but the task pool's, and than any id or text


def _type(kind: str):
    package, _, name = kind.partition("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def _values(kind: str, top: bool):
    """Values of a field of type `kind`; the huge ones only in the top-level message's own
    fields (a huge array of huge arrays would only measure the machine)."""
    if kind == "string":
        return st.one_of(STRINGS, st.just("x" * LONG)) if top else STRINGS
    if kind == "boolean":
        return st.booleans()
    if kind in ("double", "float"):
        return FLOATS
    if kind in _INTS:
        lo, hi = _INTS[kind]
        return st.one_of(st.integers(max(lo, 0), 12), st.integers(lo, hi))
    if kind.startswith("sequence<"):
        item = _values(kind[len("sequence<"):-1], False)
        return st.one_of(st.lists(item, max_size=3), item.map(lambda v: [v] * LONG)) if top else \
            st.lists(item, max_size=3)
    return _messages(_type(kind), False)


def _build(cls, fields: dict):
    msg = cls()
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


def messages(cls):
    """Any instance of cls (its seal, when it has one, left empty: the test seals it)."""
    return _messages(cls, True)


def _messages(cls, top: bool):
    kinds = {f: k for f, k in cls.get_fields_and_field_types().items() if f != "seal"}
    return st.fixed_dictionaries({f: _values(k, top) for f, k in kinds.items()}).map(lambda d: _build(cls, d))


def expected(msg, rule, grid: int):
    """None (admitted) or the reason a receiver gives msg sealed by its permitted sender."""
    try:
        canonical(msg, rule.finite)
    except BadField:
        return BAD_FIELD
    refusal = limits.check(msg, grid)
    return None if refusal is None else refusal.reason

"""A string parameter that carries some fields of a dataclass as one JSON object (no ROS).

The nodes take a campaign's pool options and a campaign rule's dispatch fields this way
(sim_world.core.campaign.campaign_options, edge_orchestrator.core.lockstep.dispatch_fields),
since ROS parameters have no nested types; a bad one is refused naming the parameter.
"""
from __future__ import annotations

import dataclasses
import json


def json_fields(name: str, text: str, cls, exclude=()) -> dict:
    """The fields of `cls` that the JSON object `text` sets ('' : none), lists as tuples,
    checked by building `cls` from them; ValueError starting with `name` otherwise."""
    known = {f.name for f in dataclasses.fields(cls)} - set(exclude)
    try:
        given = json.loads(text) if text else {}
    except ValueError as err:
        raise ValueError(f"{name}: not a JSON object ({err})") from None
    if not isinstance(given, dict) or set(given) - known:
        raise ValueError(f"{name}: must be a JSON object with keys from {sorted(known)}, got {text!r}")
    given = {k: tuple(v) if isinstance(v, list) else v for k, v in given.items()}
    try:
        cls(**given)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name}: {err}") from None
    return given

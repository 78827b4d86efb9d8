"""The policy file: who may publish, request or serve each name (SROS2's permissions).

policy.json maps a topic or service name to a rule:
    {"publish": [...]}            topic: the identities that may publish it
    {"request": [...], "serve": [...]}   service: who may call it, who may answer
    "bind": "uav_id"              the signer must be the id this field names (a UAV speaks
                                  only for itself); a dotted path reaches into a field (a
                                  service: of the request; its reply is the server's)
    "scheme": "credential"        checked with the UAV's enrolment HMAC key by the
                                  orchestrator core (status, outcome), not with a seal
    "scheme": "uav_mac"           a seal, but what a UAV sends carries HMAC-SHA256 under its
                                  MAC key (keystore.py), not Ed25519: only the infrastructure
                                  checks it (actions, route requests); replies stay Ed25519
    "uav_tags": true              a broadcast to every UAV: besides its seal it carries one tag
                                  per UAV (tags.py), and a UAV checks its tag, not Ed25519
    "rate_hz", "burst"            per-signer token bucket (defaults: the file's "rate")
    "finite": false               non-finite floats allowed (results that may be NaN)
    "max_age_s"                   older seals are stale (default 30; a receiver also refuses
                                  what was sealed before it started)
An entry of a list is an identity ("world") or a role ("role:uav"). A name absent from the
file is not permitted to anyone: a new topic must be added to the policy to be sealed.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Optional

from uav_crowd_common import names

POLICY_VERSION = 1
DEFAULT_RATE = (5000.0, 1000.0)   # messages/s and burst per signer and name
DEFAULT_MAX_AGE_S = 30.0
UAV_MAC = "uav_mac"               # the scheme of names only the infrastructure receives from UAVs
REFUSALS = "/security/refusals"   # each node's refusal counters (SecurityCounters)


@dataclass(frozen=True)
class Rule:
    publish: tuple = ()
    request: tuple = ()
    serve: tuple = ()
    bind: str = ""
    scheme: str = "seal"
    rate_hz: float = DEFAULT_RATE[0]
    burst: float = DEFAULT_RATE[1]
    finite: bool = True
    max_age_s: float = DEFAULT_MAX_AGE_S
    uav_tags: bool = False


@dataclass
class Policy:
    rules: dict = field(default_factory=dict)

    def rule(self, name: str) -> Optional[Rule]:
        return self.rules.get(name)

    @staticmethod
    def matches(entries, identity: str, role: str) -> bool:
        return identity in entries or f"role:{role}" in entries or "role:*" in entries

    def to_json(self) -> dict:
        rules = {}
        for name, r in sorted(self.rules.items()):
            d = {k: list(getattr(r, k)) for k in ("publish", "request", "serve") if getattr(r, k)}
            d.update({k: getattr(r, k) for k in ("bind",) if r.bind})
            if r.scheme != "seal":
                d["scheme"] = r.scheme
            if not r.finite:
                d["finite"] = False
            if r.uav_tags:
                d["uav_tags"] = True
            if r.max_age_s != DEFAULT_MAX_AGE_S:
                d["max_age_s"] = r.max_age_s
            if (r.rate_hz, r.burst) != DEFAULT_RATE:
                d["rate_hz"], d["burst"] = r.rate_hz, r.burst
            rules[name] = d
        return {"version": POLICY_VERSION, "rate": list(DEFAULT_RATE), "rules": rules}

    @classmethod
    def from_json(cls, data: dict) -> "Policy":
        if not isinstance(data, dict) or data.get("version") != POLICY_VERSION:
            raise ValueError(f"policy: version must be {POLICY_VERSION}")
        rate = data.get("rate", list(DEFAULT_RATE))
        rules = {}
        for name, d in data.get("rules", {}).items():
            unknown = set(d) - {"publish", "request", "serve", "bind", "scheme", "rate_hz",
                                "burst", "finite", "max_age_s", "uav_tags"}
            if unknown:
                raise ValueError(f"policy: {name}: unknown keys {sorted(unknown)}")
            rules[name] = Rule(tuple(d.get("publish", ())), tuple(d.get("request", ())),
                               tuple(d.get("serve", ())), d.get("bind", ""),
                               d.get("scheme", "seal"), float(d.get("rate_hz", rate[0])),
                               float(d.get("burst", rate[1])), bool(d.get("finite", True)),
                               float(d.get("max_age_s", DEFAULT_MAX_AGE_S)), bool(d.get("uav_tags", False)))
        return cls(rules)

    def save(self, path: str) -> None:
        with open(path, "w") as fh:
            json.dump(self.to_json(), fh, indent=2, sort_keys=True)
            fh.write("\n")

    @classmethod
    def load(cls, path: str) -> "Policy":
        with open(path) as fh:
            return cls.from_json(json.load(fh))


def default_policy() -> Policy:
    """The system's own policy: each broadcaster publishes its topics, a UAV only its own."""
    world, orch, planner, uav = (names.NODE_WORLD,), (names.NODE_ORCHESTRATOR,), (names.NODE_PLANNER,), ("role:uav",)
    rules = {names.WORLD_TICK: Rule(publish=world, uav_tags=True), names.WORLD_MAP: Rule(publish=world),
             names.ORCH_ASSIGNMENTS: Rule(publish=orch, uav_tags=True), names.ORCH_TASKS: Rule(publish=orch)}
    rules.update({t: Rule(publish=orch, finite=False) for t in (names.ORCH_PAYMENTS, names.ORCH_METRICS)})
    rules[names.UAV_ACTION] = Rule(publish=uav, bind="uav_id", scheme=UAV_MAC)
    for t in (names.UAV_STATUS, names.UAV_OUTCOME):
        rules[t] = Rule(publish=uav, bind="uav_id", scheme="credential")
    rules[names.SRV_REGISTER_UAV] = Rule(request=uav, serve=orch, bind="profile.uav_id")
    rules[names.SRV_SUBMIT_TASK] = Rule(request=world, serve=orch)
    rules[names.SRV_PLAN_ROUTE] = Rule(request=uav, serve=planner, finite=False, scheme=UAV_MAC)
    rules[REFUSALS] = Rule(publish=("role:*",), bind="node")
    return Policy(rules)

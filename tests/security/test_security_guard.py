"""Seals: who may send what, replay, staleness, bad fields, rate limits, bound replies."""
from __future__ import annotations

import copy
import math

import pytest
from rclpy.serialization import deserialize_message, serialize_message

from uav_crowd_common import names
from uav_crowd_common.secure_node import request_digest
from uav_crowd_msgs.msg import Seal, UavAction, UavObservation, WorldTick
from uav_crowd_msgs.srv import PlanRoute, RegisterUav

from security_helpers import Clock, check, guards, sealed


@pytest.fixture(scope="module")
def clock():
    return Clock()


@pytest.fixture(scope="module")
def g(tmp_path_factory, clock):
    path = str(tmp_path_factory.mktemp("ks") / "keystore")
    return {**guards(path, clock=clock), "_path": path}


def tick(episode=0, t=3):
    return WorldTick(episode=episode, tick=t, t_max=50, uavs=[UavObservation(uav_id="uav_0", energy=0.5)])


def test_a_world_tick_is_admitted_once_and_survives_the_wire(g):
    msg = sealed(g["world"], names.WORLD_TICK, tick())
    wire = deserialize_message(serialize_message(msg), WorldTick)   # what a subscriber gets
    assert check(g["uav_0"], names.WORLD_TICK, wire) is None
    assert check(g["uav_0"], names.WORLD_TICK, wire) == "replayed"
    assert g["uav_0"].counts["replayed"] == 1


def test_each_forgery_is_refused_with_its_reason(g):
    ok = sealed(g["world"], names.WORLD_TICK, tick(t=4))
    unsigned = tick()
    assert check(g["orchestrator"], names.WORLD_TICK, unsigned) == "unsigned"
    ghost = copy.deepcopy(ok)
    ghost.seal.signer = "ghost"
    assert check(g["orchestrator"], names.WORLD_TICK, ghost) == "unknown_signer"
    edited = copy.deepcopy(ok)
    edited.tick = 5                                   # a field changed after sealing
    assert check(g["orchestrator"], names.WORLD_TICK, edited) == "bad_signature"
    by_uav = sealed(g["uav_1"], names.WORLD_TICK, tick(t=6))   # a UAV speaking for the world
    assert check(g["orchestrator"], names.WORLD_TICK, by_uav) == "not_permitted"
    moved = copy.deepcopy(ok)                         # a valid seal used on another topic
    assert check(g["orchestrator"], names.ORCH_ASSIGNMENTS, moved, ) == "not_permitted"
    assert check(g["orchestrator"], names.WORLD_TICK, ok) is None


def test_a_uav_speaks_only_for_itself(g):
    own = sealed(g["uav_1"], names.UAV_ACTION, UavAction(episode=0, tick=1, uav_id="uav_1"))
    other = sealed(g["uav_1"], names.UAV_ACTION, UavAction(episode=0, tick=1, uav_id="uav_0"))
    assert check(g["world"], names.UAV_ACTION, other) == "not_permitted"
    assert check(g["world"], names.UAV_ACTION, own) is None
    reg = RegisterUav.Request(episode=0)
    reg.profile.uav_id = "uav_0"
    assert check(g["orchestrator"], names.SRV_REGISTER_UAV, sealed(g["uav_1"], names.SRV_REGISTER_UAV, reg),
                 side="request") == "not_permitted"


def test_what_was_sealed_before_the_receiver_started_or_long_ago_is_stale(g, tmp_path):
    from uav_crowd_common.security.guard import Guard
    from uav_crowd_common.security.keystore import Keystore

    old = sealed(g["world"], names.WORLD_TICK, tick(episode=2))   # a recording of an earlier launch
    ks = Keystore(g["_path"], "uav_1")
    fresh_receiver = Guard(ks.identity(), ks.directory(), ks.policy())
    assert check(fresh_receiver, names.WORLD_TICK, old) == "stale"
    assert check(fresh_receiver, names.WORLD_TICK, sealed(g["world"], names.WORLD_TICK, tick(episode=0))) is None
    ancient = tick(episode=3)
    signer, seq, _ = g["world"].seal(names.WORLD_TICK, ancient)
    seq -= 31 * 10**6                                              # 31 s older than now
    from uav_crowd_common.security import keys
    from uav_crowd_common.security.framing import signed_bytes

    sig = keys.sign(g["world"].identity.key, signed_bytes(signer, seq, g["world"]._payload(
        names.WORLD_TICK, ancient, b"", False)))
    ancient.seal = Seal(signer=signer, seq=seq, signature=sig)
    assert check(g["planner"], names.WORLD_TICK, ancient) == "stale"


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_fields_are_refused(g, value):
    msg = sealed(g["uav_0"], names.UAV_ACTION, UavAction(episode=0, tick=2, uav_id="uav_0", target_radius=value))
    assert check(g["world"], names.UAV_ACTION, msg) == "bad_field"


def test_oversized_messages_are_refused(g):
    msg = tick()
    msg.uavs[0].uav_id = "u" * (1 << 20)
    msg.seal = Seal(signer="world", seq=10**15, signature="0" * 128)
    assert check(g["uav_1"], names.WORLD_TICK, msg) == "bad_field"


def test_a_flood_of_valid_messages_is_rate_limited(g, clock):
    rule = g["world"].policy.rule(names.UAV_ACTION)
    reasons = [check(g["world"], names.UAV_ACTION, sealed(g["uav_0"], names.UAV_ACTION,
                                                          UavAction(episode=0, tick=9, uav_id="uav_0")))
               for _ in range(int(rule.burst) + 5)]
    assert reasons.count("rate_limited") >= 5 and reasons[0] is None
    clock.t += 1.0                                   # the bucket refills
    assert check(g["world"], names.UAV_ACTION, sealed(g["uav_0"], names.UAV_ACTION,
                                                      UavAction(episode=0, tick=9, uav_id="uav_0"))) is None


def test_a_reply_is_bound_to_its_request(g):
    req_a, req_b = PlanRoute.Request(seed=1), PlanRoute.Request(seed=2)
    res = sealed(g["planner"], names.SRV_PLAN_ROUTE, PlanRoute.Response(success=True, cost_j=math.inf),
                 request_digest(req_a))
    assert check(g["uav_0"], names.SRV_PLAN_ROUTE, res, "serve", request_digest(req_b)) == "bad_signature"
    assert check(g["uav_0"], names.SRV_PLAN_ROUTE, res, "serve", request_digest(req_a)) is None
    rogue = sealed(g["uav_1"], names.SRV_PLAN_ROUTE, PlanRoute.Response(success=True), request_digest(req_a))
    assert check(g["uav_0"], names.SRV_PLAN_ROUTE, rogue, "serve", request_digest(req_a)) == "not_permitted"


def test_private_keys_are_not_in_a_seal_or_a_repr(g):
    from cryptography.hazmat.primitives import serialization

    ident = g["world"].identity
    raw = ident.key.private_bytes(serialization.Encoding.Raw, serialization.PrivateFormat.Raw,
                                  serialization.NoEncryption())
    msg = sealed(g["world"], names.WORLD_TICK, tick(t=40))
    assert raw.hex() not in repr(msg) + repr(ident) + repr(g["world"].__dict__.get("identity"))
    assert raw not in serialize_message(msg)

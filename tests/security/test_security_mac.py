"""UAV MAC keys: what a UAV sends to the infrastructure (actions, route requests) carries
HMAC-SHA256 under its own key; broadcasts and replies stay Ed25519, so a UAV still cannot
forge the world, the orchestrator or the planner, nor (holding its key only) another UAV."""
from __future__ import annotations

import pytest
from rclpy.serialization import deserialize_message, serialize_message

from uav_crowd_common import names
from uav_crowd_common.secure_node import request_digest
from uav_crowd_common.security import keys
from uav_crowd_common.security.framing import signed_bytes
from uav_crowd_common.security.guard import Guard
from uav_crowd_common.security.keystore import Keystore
from uav_crowd_msgs.msg import Seal, UavAction
from uav_crowd_msgs.srv import PlanRoute

from security_helpers import check, guards, sealed


@pytest.fixture(scope="module")
def g(tmp_path_factory):
    path = str(tmp_path_factory.mktemp("ks") / "keystore")
    return {**guards(path), "_path": path}


def action(uav_id: str, t: int = 1) -> UavAction:
    return UavAction(episode=0, tick=t, uav_id=uav_id, flying=True)


def test_a_uav_holds_only_its_own_mac_key_and_the_infrastructure_every_uavs(g):
    path = g["_path"]
    own = {u: Keystore(path, u).mac_keys() for u in ("uav_0", "uav_1")}
    assert set(own["uav_0"]) == {"uav_0"} and set(own["uav_1"]) == {"uav_1"}
    assert own["uav_0"]["uav_0"] != own["uav_1"]["uav_1"]
    for infra in ("world", "orchestrator", "planner"):
        assert Keystore(path, infra).mac_keys() == {**own["uav_0"], **own["uav_1"]}


def test_an_action_carries_a_mac_that_the_world_admits_after_the_wire(g):
    msg = sealed(g["uav_0"], names.UAV_ACTION, action("uav_0", t=2))
    assert len(msg.seal.signature) == keys.MAC_HEX
    wire = deserialize_message(serialize_message(msg), UavAction)
    assert check(g["world"], names.UAV_ACTION, wire) is None
    assert check(g["world"], names.UAV_ACTION, wire) == "replayed"


def test_a_mac_made_with_one_uavs_key_does_not_verify_as_another(g):
    forged = action("uav_0", t=3)
    signer, seq, _ = g["uav_1"].seal(names.UAV_ACTION, forged)
    data = signed_bytes("uav_0", seq, g["uav_1"]._payload(names.UAV_ACTION, forged, b"", False))
    forged.seal = Seal(signer="uav_0", seq=seq, signature=keys.mac(g["uav_1"]._mac_keys["uav_1"], data))
    assert check(g["world"], names.UAV_ACTION, forged) == "bad_signature"
    edited = sealed(g["uav_0"], names.UAV_ACTION, action("uav_0", t=4))
    edited.flying = False                             # a field changed after sealing
    assert check(g["world"], names.UAV_ACTION, edited) == "bad_signature"


def test_an_ed25519_signature_is_not_taken_where_the_policy_wants_a_mac(g):
    msg = action("uav_0", t=5)
    signer, seq, _ = g["uav_0"].seal(names.UAV_ACTION, msg)
    data = signed_bytes(signer, seq, g["uav_0"]._payload(names.UAV_ACTION, msg, b"", False))
    msg.seal = Seal(signer=signer, seq=seq, signature=keys.sign(g["uav_0"].identity.key, data))
    assert check(g["world"], names.UAV_ACTION, msg) == "bad_signature"


def test_a_receiver_without_the_uavs_mac_key_refuses_and_counts(g):
    msg = sealed(g["uav_0"], names.UAV_ACTION, action("uav_0", t=6))
    other_uav = g["uav_1"]
    before = other_uav.counts["unknown_signer"]
    assert check(other_uav, names.UAV_ACTION, msg) == "unknown_signer"
    assert other_uav.counts["unknown_signer"] == before + 1


def test_route_requests_carry_a_mac_and_the_planners_reply_stays_ed25519(g):
    req = sealed(g["uav_0"], names.SRV_PLAN_ROUTE, PlanRoute.Request(seed=7))
    assert len(req.seal.signature) == keys.MAC_HEX
    assert check(g["planner"], names.SRV_PLAN_ROUTE, req, "request") is None
    res = PlanRoute.Response(success=True)
    signer, seq, sig = g["planner"].seal(names.SRV_PLAN_ROUTE, res, request_digest(req), "serve")
    res.seal = Seal(signer=signer, seq=seq, signature=sig)
    assert len(sig) == keys.SIGNATURE_HEX
    assert check(g["uav_0"], names.SRV_PLAN_ROUTE, res, "serve", request_digest(req)) is None


def test_a_keystore_without_mac_keys_cannot_seal_a_mac_name(g):
    ks = Keystore(g["_path"], "uav_0")
    no_keys = Guard(ks.identity(), ks.directory(), ks.policy())
    with pytest.raises(ValueError, match="no MAC key"):
        no_keys.seal(names.UAV_ACTION, action("uav_0"))


def test_a_signed_message_refused_for_its_fields_does_not_take_the_senders_sequence(g):
    from uav_crowd_common.security import limits
    from uav_crowd_msgs.msg import Cell

    world = g["world"]
    honest = sealed(g["uav_0"], names.UAV_ACTION, action("uav_0", t=20))     # sealed first
    rogue = action("uav_0", t=20)
    rogue.target = Cell(x=63, y=0)                                            # off a 16 x 16 map
    rogue = sealed(g["uav_0"], names.UAV_ACTION, rogue)                       # a later sequence
    assert rogue.seal.seq > honest.seal.seq

    def fields_of(msg):
        return lambda: limits.check(msg, 16)

    s = rogue.seal
    refused = world.check(names.UAV_ACTION, rogue, s.signer, s.seq, s.signature, fields=fields_of(rogue))
    assert refused is not None and refused.reason == "out_of_range"
    s = honest.seal   # arrives after the refused one: not a replay of it
    assert world.check(names.UAV_ACTION, honest, s.signer, s.seq, s.signature, fields=fields_of(honest)) is None

"""Per-UAV tags on the world's ticks and the orchestrator's assignments (security/tags.py): a UAV
checks the tag made for it under the key only it and the broadcaster hold; no other UAV, and no
other infrastructure node, can make one it accepts; every other receiver checks the signature."""
from __future__ import annotations

import os

import pytest
from rclpy.serialization import deserialize_message, serialize_message

from uav_crowd_common import names
from uav_crowd_common.security import guard as guard_module
from uav_crowd_common.security import tags
from uav_crowd_common.security.framing import signed_bytes
from uav_crowd_common.security.guard import Guard
from uav_crowd_common.security.keystore import TAG_KEY_FILE, Keystore
from uav_crowd_common.security.policy import Policy, default_policy
from uav_crowd_msgs.msg import AssignmentArray, UavObservation, WorldTick

from security_helpers import check, guards, sealed

UAVS = ("uav_0", "uav_1", "uav_2")


@pytest.fixture()
def g(tmp_path):
    path = str(tmp_path / "keystore")
    return {**guards(path, n_uavs=3), "_path": path}


@pytest.fixture()
def verifies(monkeypatch):
    calls = []
    real = guard_module.keys.verify

    def counted(public, signature, data):
        calls.append(signature)
        return real(public, signature, data)

    monkeypatch.setattr(guard_module.keys, "verify", counted)
    return calls


def tick(t: int) -> WorldTick:
    return WorldTick(episode=0, tick=t, uavs=[UavObservation(uav_id=u, energy=0.5) for u in UAVS])


def wire(msg):
    return deserialize_message(serialize_message(msg), type(msg))


def forge_tags(msg, name: str, signer: str, key_of: dict) -> None:
    """Tags over msg as `signer` would make them, each under the key key_of[uav] (a forger's)."""
    data = signed_bytes(signer, msg.seal.seq, Guard._payload(name, msg, b"", True))
    ids = sorted(key_of)
    msg.seal.tag_for = ids
    msg.seal.tags = list(b"".join(tags.tag(key_of[u], tags.digest(data)) for u in ids))


def test_each_broadcaster_uav_pair_has_a_key_no_third_enclave_holds(g):
    path = g["_path"]
    held = {e: Keystore(path, e).tag_keys() for e in ("world", "orchestrator", "planner", *UAVS)}
    assert held["planner"] == {}
    assert set(held["world"]) == set(held["orchestrator"]) == set(UAVS)
    for u in UAVS:
        assert set(held[u]) == {"world", "orchestrator"}
        assert held[u]["world"] == held["world"][u] != held["orchestrator"][u] == held[u]["orchestrator"]
    pair_keys = [held["world"][u] for u in UAVS] + [held["orchestrator"][u] for u in UAVS]
    assert len(set(pair_keys)) == len(pair_keys)
    assert all(oct(os.stat(os.path.join(path, "enclaves", e, TAG_KEY_FILE)).st_mode)[-3:] == "600"
               for e in ("world", "orchestrator", *UAVS))


def test_a_tick_and_assignments_reach_every_uav_by_its_tag_without_an_ed25519_verify(g, verifies):
    for name, msg, signer in ((names.WORLD_TICK, tick(1), "world"),
                              (names.ORCH_ASSIGNMENTS, AssignmentArray(episode=0, tick=1), "orchestrator")):
        msg = wire(sealed(g[signer], name, msg))
        assert list(msg.seal.tag_for) == sorted(UAVS) and len(msg.seal.tags) == 3 * tags.TAG_BYTES
        assert [check(g[u], name, msg) for u in UAVS] == [None] * 3
    assert verifies == []
    # the infrastructure is not tagged: it verifies the signature
    assert check(g["orchestrator"], names.WORLD_TICK, wire(sealed(g["world"], names.WORLD_TICK, tick(2)))) is None
    assert len(verifies) == 1


def test_a_uav_cannot_tag_the_world_for_another_uav_nor_can_the_orchestrator(g):
    path = g["_path"]
    uav_1_keys = Keystore(path, "uav_1").tag_keys()
    orch_keys = Keystore(path, "orchestrator").tag_keys()
    msg = sealed(g["world"], names.WORLD_TICK, tick(3))
    msg.tick = 4                                       # content changed after sealing
    forge_tags(msg, names.WORLD_TICK, "world", {u: uav_1_keys["world"] for u in UAVS})
    assert check(g["uav_2"], names.WORLD_TICK, msg) == "bad_signature"
    assert check(g["uav_1"], names.WORLD_TICK, msg) is None    # only itself: its own key
    forge_tags(msg, names.WORLD_TICK, "world", orch_keys)       # the orchestrator's pair keys
    assert check(g["uav_0"], names.WORLD_TICK, msg) == "bad_signature"


def test_a_wrong_or_malformed_tag_is_refused_and_a_missing_one_falls_back_to_the_signature(g, verifies):
    msg = sealed(g["world"], names.WORLD_TICK, tick(5))
    good = bytes(msg.seal.tags)
    msg.seal.tags = list(good[:-1] + bytes([good[-1] ^ 1]))
    assert check(g[sorted(UAVS)[-1]], names.WORLD_TICK, msg) == "bad_signature"
    msg.seal.tags = list(good[:-3])                           # not 16 bytes per id
    assert check(g["uav_0"], names.WORLD_TICK, msg) == "bad_signature"
    msg.seal.tag_for, msg.seal.tags = [u for u in msg.seal.tag_for if u != "uav_1"], []
    assert check(g["uav_1"], names.WORLD_TICK, msg) is None and len(verifies) == 1
    flood = sealed(g["world"], names.WORLD_TICK, tick(6))
    flood.seal.tag_for = ["uav_0"] * (names.MAX_UAVS + 1)
    assert check(g["uav_0"], names.WORLD_TICK, flood) == "oversized"


def test_agents_of_one_process_hash_a_shared_tick_once(g, monkeypatch):
    digests = []
    real = tags.digest
    monkeypatch.setattr(tags, "digest", lambda data: digests.append(1) or real(data))
    msg = wire(sealed(g["world"], names.WORLD_TICK, tick(7)))
    digests.clear()
    assert [check(g[u], names.WORLD_TICK, msg) for u in UAVS] == [None] * 3
    assert len(digests) == 1
    assert check(g["uav_0"], names.WORLD_TICK, wire(msg)) == "replayed" and len(digests) == 2


def test_a_keystore_without_tag_keys_signs_only_and_the_policy_keeps_uav_tags(g, verifies):
    path = g["_path"]
    for e in ("world", "uav_0"):
        os.remove(os.path.join(path, "enclaves", e, TAG_KEY_FILE))
    world, uav_0 = Guard.of(Keystore(path, "world")), Guard.of(Keystore(path, "uav_0"))
    msg = sealed(world, names.WORLD_TICK, tick(8))
    assert list(msg.seal.tag_for) == []
    verifies.clear()   # the directories' own checks
    assert check(uav_0, names.WORLD_TICK, msg) is None and len(verifies) == 1
    policy = default_policy()
    assert Policy.from_json(policy.to_json()).rules == policy.rules
    assert {n for n, r in policy.rules.items() if r.uav_tags} == {names.WORLD_TICK, names.ORCH_ASSIGNMENTS}

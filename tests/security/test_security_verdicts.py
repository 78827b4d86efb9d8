"""One Ed25519 verification per process for a message object its agents share (a container of
K agents, uav_agent.shared): the second agent reuses the first one's verdict, but only for that
very object under that seal; a copy, an edited object or another signature is verified again.
The ticks here carry no per-UAV tags (as from a keystore made before tags, or to a receiver
that is not tagged): a tagged receiver checks its tag instead (test_security_tags.py)."""
from __future__ import annotations

import pytest
from rclpy.serialization import deserialize_message, serialize_message

from uav_crowd_common import names
from uav_crowd_common.security import guard as guard_module
from uav_crowd_msgs.msg import UavObservation, WorldTick

from security_helpers import check, guards, sealed


@pytest.fixture()
def g(tmp_path):
    return guards(str(tmp_path / "keystore"), n_uavs=3)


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
    uavs = [UavObservation(uav_id=f"uav_{i}", energy=0.5) for i in range(3)]
    return WorldTick(episode=0, tick=t, uavs=uavs)


def untagged(msg):
    msg.seal.tag_for, msg.seal.tags = [], []
    return msg


def test_agents_of_one_process_verify_a_shared_tick_once_and_each_admits_it(g, verifies):
    msg = untagged(sealed(g["world"], names.WORLD_TICK, tick(1)))
    assert [check(g[u], names.WORLD_TICK, msg) for u in ("uav_0", "uav_1", "uav_2")] == [None] * 3
    assert len(verifies) == 1
    # each guard keeps its own replay record: the same object again is a replay for each
    assert [check(g[u], names.WORLD_TICK, msg) for u in ("uav_0", "uav_1")] == ["replayed"] * 2


def test_a_copy_or_an_edited_object_is_verified_again(g, verifies):
    msg = untagged(sealed(g["world"], names.WORLD_TICK, tick(2)))
    assert check(g["uav_0"], names.WORLD_TICK, msg) is None
    copy = deserialize_message(serialize_message(msg), WorldTick)   # another object, same bytes
    assert check(g["uav_1"], names.WORLD_TICK, copy) is None
    assert len(verifies) == 2
    forged = deserialize_message(serialize_message(msg), WorldTick)
    forged.tick = 3                                  # the seal of tick 2 on other content
    assert check(g["uav_2"], names.WORLD_TICK, forged) == "bad_signature"


def test_a_known_object_under_another_signature_is_verified_and_refused(g, verifies):
    msg = untagged(sealed(g["world"], names.WORLD_TICK, tick(4)))
    assert check(g["uav_0"], names.WORLD_TICK, msg) is None
    good = msg.seal.signature
    msg.seal.signature = good[:-2] + ("00" if good[-2:] != "00" else "11")
    assert check(g["uav_1"], names.WORLD_TICK, msg) == "bad_signature"
    assert len(verifies) == 2

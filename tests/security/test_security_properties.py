"""Property tests (hypothesis) of the checks every handler runs first: whatever a sender puts
in the fields or the seal, the check returns a counted reason or admits, and never raises;
only the honest sender's untouched message is admitted."""
from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from rclpy.serialization import deserialize_message, serialize_message

from edge_orchestrator.core.messages import SignedEnvelope
from edge_orchestrator.secure_reports import admit_report
from uav_crowd_common import names
from uav_crowd_common.security.guard import REASONS
from uav_crowd_msgs.msg import Cell, Seal, UavAction
from uav_crowd_msgs.srv import SubmitTask

from security_helpers import guards, sealed

u32 = st.integers(0, 2**32 - 1)
floats = st.floats(allow_nan=True, allow_infinity=True)
text = st.text(max_size=300)
SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def g(tmp_path_factory):
    return guards(str(tmp_path_factory.mktemp("ks") / "keystore"))


def action(uav_id, episode, tick, act, radius, x, y):
    return UavAction(uav_id=uav_id, episode=episode, tick=tick, action=act, target_radius=radius,
                     target=Cell(x=x, y=y), flying=True)


@SETTINGS
@given(uav_id=text, episode=u32, tick=u32, act=st.integers(0, 255), radius=floats,
       x=st.integers(-2**31, 2**31 - 1), y=st.integers(-2**31, 2**31 - 1))
def test_an_honest_action_is_admitted_iff_its_fields_are_sane(g, uav_id, episode, tick, act, radius, x, y):
    msg = sealed(g["uav_0"], names.UAV_ACTION, action("uav_0", episode, tick, act, radius, x, y))
    wire = deserialize_message(serialize_message(msg), UavAction)
    r = g["world"].check(names.UAV_ACTION, wire, wire.seal.signer, wire.seal.seq, wire.seal.signature)
    if math.isfinite(radius):
        assert r is None or r.reason in ("stale", "rate_limited")
    else:
        assert r.reason == "bad_field"


@SETTINGS
@given(signer=text, seq=st.integers(0, 2**64 - 1), signature=text, uav_id=text, radius=floats)
def test_a_forged_seal_is_never_admitted(g, signer, seq, signature, uav_id, radius):
    msg = action(uav_id[:64], 0, 1, 0, radius, 0, 0)
    msg.seal = Seal(signer=signer, seq=seq, signature=signature)
    r = g["world"].check(names.UAV_ACTION, msg, signer, seq, signature)
    assert r is not None and r.reason in REASONS


@SETTINGS
@given(task_id=text, urgency=floats, value=floats, deadline=u32, episode=u32)
def test_a_task_submission_from_anyone_but_the_world_is_refused(g, task_id, urgency, value, deadline, episode):
    req = SubmitTask.Request(episode=episode)
    req.task.task_id, req.task.urgency, req.task.value, req.task.deadline_tick = task_id, urgency, value, deadline
    forged = sealed(g["uav_1"], names.SRV_SUBMIT_TASK, req)
    r = g["orchestrator"].check(names.SRV_SUBMIT_TASK, forged, forged.seal.signer, forged.seal.seq,
                                forged.seal.signature, "request")
    assert r is not None and r.reason in ("not_permitted", "bad_field")


class _Secure:
    enabled = True

    def __init__(self):
        self.counted = []

    def count(self, name, reason, text):
        self.counted.append(reason)


class _Registry:
    def authenticate(self, env):
        from edge_orchestrator.core.credentials import verify_message
        from edge_orchestrator.core.validation import UNKNOWN_UAV, Rejected

        if env.uav_id != "uav_0":
            raise Rejected(UNKNOWN_UAV, "uav_id", "not registered")
        verify_message(b"k" * 32, env.uav_id, env.seq, env.payload, env.signature, 0)


@SETTINGS
@given(uav_id=text, seq=st.one_of(st.integers(), st.floats(), st.none(), text),
       payload=st.one_of(st.binary(max_size=5000), text, st.none()), signature=st.one_of(text, st.none()))
def test_the_report_precheck_never_raises(uav_id, seq, payload, signature):
    secure = _Secure()
    assert not admit_report(secure, names.UAV_STATUS, _Registry(), SignedEnvelope(uav_id, seq, payload, signature))
    assert len(secure.counted) == 1 and secure.counted[0] in REASONS

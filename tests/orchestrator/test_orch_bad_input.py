"""Each kind of bad input is refused with its reason, counted, and leaves state unchanged."""
import math

import pytest

from edge_orchestrator.core.credentials import CredentialAuthority, make_throwaway_secret
from edge_orchestrator.core.messages import Participant, SignedEnvelope, encode_payload
from edge_orchestrator.core.registry import UavProfile

from orchestrator_helpers import build


@pytest.fixture
def setup():
    orch, parts = build(3)
    orch.submit_task("t0", (5, 5), 0.9, 0.0, 100, 1.0, 0.0)
    orch.submit_task("t1", (6, 6), 0.9, 0.0, 100, 1.0, 0.0)
    orch.dispatch_round(1.0)
    return orch, parts


def _holder(orch, task):
    return orch.pool.tasks[task].uav


def _stranger():
    cred = CredentialAuthority(make_throwaway_secret()).issue("ghost", 0.0)
    return cred, Participant(cred)


def _cases(orch, parts):
    p0 = parts["uav0"]
    h0 = parts[_holder(orch, "t0")]
    not_h0 = next(p for u, p in parts.items() if u != _holder(orch, "t0"))
    ghost_cred, ghost = _stranger()
    env = p0.status((1, 1), 0.5, 0.0)
    orch.report_status(env, 1.5)   # accepted once, replayed below
    ok = p0.status((1, 1), 0.5, 0.0)
    return [
        ("non_finite", lambda: orch.report_status(p0.status((1, 1), math.nan, 0.0), 2.0)),
        ("non_finite", lambda: orch.report_status(p0.status((1, 1), 0.5, math.inf), 2.0)),
        ("non_finite", lambda: orch.submit_task("t9", (1, 1), 0.5, 0.0, 10, math.nan, 2.0)),
        ("non_finite", lambda: orch.dispatch_round(math.inf)),
        ("out_of_range", lambda: orch.report_status(p0.status((16, 0), 0.5, 0.0), 2.0)),
        ("out_of_range", lambda: orch.report_status(p0.status((1, 1), 1.5, 0.0), 2.0)),
        ("out_of_range", lambda: orch.submit_task("t9", (1, 1), 0.0, 0.0, 10, 1.0, 2.0)),
        ("out_of_range", lambda: orch.submit_task("t9", (1, 1), 0.5, -1.0, 10, 1.0, 2.0)),
        ("out_of_range", lambda: orch.submit_task("t9", (1, 1), 0.5, 0.0, 0, 1.0, 2.0)),
        ("oversized", lambda: orch.submit_task("t" * 65, (1, 1), 0.5, 0.0, 10, 1.0, 2.0)),
        ("oversized", lambda: orch.submit_task("t9", (1, 1, 1), 0.5, 0.0, 10, 1.0, 2.0)),
        ("oversized", lambda: orch.report_status(p0.sign({"kind": "status", "cell": [1, 1],
                                                          "energy": 0.5, "payload": 0.0,
                                                          "available": True, "x": 1}), 2.0)),
        ("oversized", lambda: orch.report_status(p0.sign({"kind": "heartbeat",
                                                          "pad": "x" * 5000}), 2.0)),
        ("bad_type", lambda: orch.report_status(p0.sign({"kind": "status", "cell": [1, 1],
                                                         "energy": "full", "payload": 0.0,
                                                         "available": True}), 2.0)),
        ("bad_type", lambda: orch.heartbeat(p0.status((1, 1), 0.5, 0.0), 2.0)),
        ("bad_type", lambda: orch.report_status("not an envelope", 2.0)),
        ("unknown_uav", lambda: orch.report_status(ghost.status((1, 1), 0.5, 0.0), 2.0)),
        ("unknown_task", lambda: orch.report_outcome(h0.outcome("nope", True), 2.0)),
        ("not_assigned", lambda: orch.report_outcome(not_h0.outcome("t0", True), 2.0)),
        ("not_assigned", lambda: orch.report_status(not_h0.status((1, 1), 0.5, 0.0, "t0"), 2.0)),
        ("unsigned", lambda: orch.report_status(SignedEnvelope("uav0", ok.seq, ok.payload, None), 2.0)),
        ("bad_signature", lambda: orch.report_status(
            SignedEnvelope("uav0", ok.seq, ok.payload.replace(b"0.5", b"0.9"), ok.signature), 2.0)),
        ("bad_signature", lambda: orch.report_status(
            SignedEnvelope("uav1", ok.seq, ok.payload, ok.signature), 2.0)),
        ("replayed", lambda: orch.report_status(env, 2.0)),
        ("id_mismatch", lambda: orch.heartbeat(p0.sign({"kind": "heartbeat", "uav_id": "uav1"}), 2.0)),
        ("id_mismatch", lambda: orch.register("uav7", UavProfile(),
                                              orch.issue_credential("uav8", 0.0).token, 2.0)),
        ("bad_token", lambda: orch.register("ghost", UavProfile(), ghost_cred.token, 2.0)),
        ("unsigned", lambda: orch.register("uav7", UavProfile(), None, 2.0)),
        ("duplicate_id", lambda: orch.register("uav0", UavProfile(),
                                               orch.issue_credential("uav0", 0.0).token, 2.0)),
        ("duplicate_id", lambda: orch.submit_task("t0", (1, 1), 0.5, 0.0, 10, 1.0, 2.0)),
        ("out_of_range", lambda: orch.register("uav7", UavProfile(rep_prior=2.0),
                                               orch.issue_credential("uav7", 0.0).token, 2.0)),
    ]


def test_each_bad_input_rejected_counted_state_unchanged(setup):
    orch, parts = setup
    cases = _cases(orch, parts)
    for reason, call in cases:
        before = orch.snapshot()
        counted = orch.rejections[reason]
        with pytest.raises(ValueError) as exc:
            call()
        assert getattr(exc.value, "reason", None) == reason, (reason, str(exc.value))
        assert orch.rejections[reason] == counted + 1
        assert orch.snapshot() == before, reason
    assert sum(orch.rejections.values()) == len(cases)
    assert len(orch.rejection_log) == len(cases)
    # still running: a good report after all that is accepted
    orch.report_status(parts["uav0"].status((2, 2), 0.4, 0.0), 3.0)
    assert orch.registry.uavs["uav0"].status.cell == (2, 2)
    report = orch.end_episode(10.0, uav_steps=10)
    assert report.metrics.rejections == len(cases)
    assert sum(report.rejections.values()) == len(cases)

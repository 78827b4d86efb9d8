"""The orchestrator node over ROS: registration, signed reports and every bad input refused,
counted and without effect, payments and metrics at the episode's end (its tick protocol:
test_orch_lockstep.py)."""
from __future__ import annotations

import math

import pytest

from uav_crowd_msgs.msg import Cell, EpisodeMetrics, PaymentArray, Task, TaskOutcome, UavStatus

from edge_orchestrator.conversions import sign_outcome, sign_status, status_payload
from edge_orchestrator.core.credentials import CredentialAuthority, make_throwaway_secret
from edge_orchestrator.core.messages import Participant
from edge_orchestrator.core.task_pool import TaskState
from orchestrator_rig import Rig, grid_map, task, world_tick

UAVS = ("uav_0", "uav_1")


@pytest.fixture
def rig(make_rig):
    return lambda **params: make_rig(Rig, **{"tick_timeout_s": 2.0, **params})


def _episode(r, registered=UAVS, tasks=(task(0, (5, 5)),)):
    """Episode 0's map, the registrations and submissions."""
    r.map_pub.publish(grid_map())
    for uid in registered:
        assert r.register(uid).accepted
    for x in tasks:
        assert r.submit(x).accepted


def _tick(r, t, reports=(), holder=None):
    """Tick t: `reports` (built before each UAV's own status, so fed before it), each UAV's
    status (the holder's naming task0), then once the node holds them all, WorldTick t; the
    answer. Returns (answer, reasons the facade counted during the tick)."""
    before = dict(r.node.rejections)
    reports = list(reports)
    own = [r.status(u, t, (i, 0), task_id="task0" if u == holder else "",
                    state=UavStatus.STATE_EN_ROUTE if u == holder else UavStatus.STATE_IDLE)
           for i, u in enumerate(UAVS)]
    r.publish(reports + own)
    held = len(reports) + len(own)
    assert r.spin_until(r.ex, lambda: _buffered(r, t) >= held, 5.0), (_buffered(r, t), held)
    r.tick_pub.publish(world_tick(0, t, [((i, 0), True, {}) for i in range(len(UAVS))], steps=t))
    answer = r.answer(t)
    after = r.node.rejections
    return answer, {k: after[k] - before.get(k, 0) for k in after if after[k] != before.get(k, 0)}


def _buffered(r, t) -> int:
    return sum(len(m) for m in r.node.ep._msgs.get(t, {}).values()) if r.node.ep else 0


def _holder(r, answer) -> str:
    (a,) = answer.assignments
    assert a.task_id == "task0"
    return a.uav_id


def test_signing_helpers_define_the_payload():
    cred = CredentialAuthority(make_throwaway_secret()).issue("uav7", 0.0)
    part = Participant(cred)
    msg = sign_status(UavStatus(uav_id="uav7", cell=Cell(x=1, y=2), energy=0.5), part)
    assert msg.seq == 1 and len(msg.signature) == 64
    assert sign_status(UavStatus(uav_id="uav7"), part).seq == 2
    assert b'"cell":[1,2]' in status_payload(msg)
    with pytest.raises(ValueError, match="uav_id"):
        sign_status(UavStatus(uav_id="uav8"), part)


def test_registration_accepts_valid_token_and_rejects_bad_ones(rig):
    r = rig()
    _episode(r, registered=(), tasks=())
    ok = r.register("uav_0", rep_prior=0.7)
    assert ok.accepted and ok.rep == pytest.approx(0.7)
    forged = CredentialAuthority(make_throwaway_secret()).issue("uav_1", 0.0).token
    cases = [("bad_token", dict(uid="uav_1", token=forged)),
             ("unsigned", dict(uid="uav_1", token="")),
             ("id_mismatch", dict(uid="uav_2", token=r.node.issue_credential("uav_3").token)),
             ("duplicate_id", dict(uid="uav_0", token=r.node.issue_credential("uav_0").token)),
             ("bad_token", dict(uid="uav_1", token="v1|uav_1|0.0|abc|" + "0" * 64)),
             ("out_of_range", dict(uid="uav_1", token=None, rep_prior=1.5)),
             ("non_finite", dict(uid="uav_1", token=None, rep_prior=math.nan))]
    for reason, kw in cases:
        before = r.node.rejections[reason]
        res = r.register(**kw)
        assert not res.accepted and reason in res.message
        assert r.node.rejections[reason] == before + 1
    assert sorted(r.node.orch.registry.uavs) == ["uav_0"]
    assert r.register("uav_1").accepted     # still answering


def test_each_bad_report_is_rejected_with_its_tick_and_counted(rig):
    r = rig()
    _episode(r)
    a0, _ = _tick(r, 0)
    holder = _holder(r, a0)
    other = next(u for u in UAVS if u != holder)
    stranger = Participant(CredentialAuthority(make_throwaway_secret()).issue("ghost", 0.0))
    t = 1

    def bad(reason, *msgs):
        nonlocal t
        answer, counted = _tick(r, t, msgs, holder)
        assert counted == {reason: 1}, (reason, counted)
        assert answer.assignments == [] and not answer.episode_done
        t += 1

    unsigned = r.status(other, t, (3, 3))
    unsigned.signature = ""
    bad("unsigned", unsigned)
    forged = r.status(other, t, (3, 3))
    forged.cell.x = 4                       # altered after signing
    bad("bad_signature", forged)
    borrowed = sign_status(UavStatus(uav_id="ghost", episode=0, tick=t, cell=Cell(x=1, y=1)), stranger)
    borrowed.uav_id = other                 # someone else's signature under other's id
    bad("bad_signature", borrowed)
    bad("unknown_uav", sign_status(UavStatus(uav_id="ghost", episode=0, tick=t), stranger))
    twice = r.status(other, t, (0, 1))
    bad("replayed", twice, twice)
    bad("not_assigned", r.status(other, t, (0, 1), task_id="task0"))
    bad("not_assigned", r.outcome(other, t, "task0"))
    bad("unknown_task", r.outcome(holder, t, "nope"))
    bad("unknown_uav", sign_outcome(TaskOutcome(uav_id="ghost", episode=0, tick=t, task_id="task0"),
                                    stranger))
    task0 = r.node.orch.pool.tasks["task0"]
    assert task0.state is TaskState.IN_PROGRESS and task0.uav == holder   # as if none came
    assert r.node.internal_errors == 0 and r.node.counts["stale"] == 0


def test_each_bad_submission_is_refused_counted_and_the_node_keeps_answering(rig):
    r = rig()
    _episode(r)
    snap = r.node.orch.snapshot()
    for reason, fields in [("oversized", dict(task_id="z" * 10_000)),
                           ("non_finite", dict(task_id="task1", urgency=math.nan)),
                           ("out_of_range", dict(task_id="task1", urgency=2.0)),
                           ("out_of_range", dict(task_id="task1", goal=Cell(x=0, y=500))),
                           ("out_of_range", dict(task_id="task1", deadline_tick=0)),
                           ("non_finite", dict(task_id="task1", value=math.inf)),
                           ("duplicate_id", dict(task_id="task0")),
                           ("out_of_range", dict(task_id="bad id!"))]:
        msg = task(1, (3, 3))
        for k, v in fields.items():
            setattr(msg, k, v)
        before = r.node.rejections[reason]
        res = r.submit(msg)
        assert not res.accepted and reason in res.message
        assert r.node.rejections[reason] == before + 1
    assert r.node.orch.snapshot() == snap
    assert r.node.internal_errors == 0
    assert r.submit(task(1, (3, 3))).accepted             # still answering, state intact
    assert r.node.orch.pool.tasks["task0"].state is TaskState.QUEUED


def test_episode_end_publishes_payments_and_metrics(rig):
    r = rig(seed=5)
    _episode(r)
    holder = _holder(r, _tick(r, 0)[0])
    i, other = UAVS.index(holder), next(u for u in UAVS if u != holder)
    r.publish([r.status(holder, 1, (5, 5), task_id="task0", state=UavStatus.STATE_EN_ROUTE),
               r.outcome(holder, 1, "task0"), r.status(holder, 1, (5, 5)),
               r.status(other, 1, (1 - i, 0), task_id="task0"),   # one bad input the metrics count
               r.status(other, 1, (1 - i, 0))])
    assert r.spin_until(r.ex, lambda: _buffered(r, 1) == 5, 5.0)
    cells = [((5, 5) if j == i else (j, 0), True, {"reached": j == i}) for j in range(len(UAVS))]
    r.tick_pub.publish(world_tick(0, 1, cells, steps=1))
    assert r.answer(1).episode_done
    assert r.spin_until(r.ex, lambda: r.got[PaymentArray] and r.got[EpisodeMetrics], 5.0)
    (pay,), (met,) = r.got[PaymentArray], r.got[EpisodeMetrics]
    (rec,) = pay.records
    assert rec.uav_id == holder and rec.task_id == "task0" and rec.payment > 0
    assert pay.total_payment == pytest.approx(rec.payment) and pay.episode == 0
    assert met.success == 1.0 and met.rejected_inputs == 1 and met.seed == 5
    assert met.method == "proposed" and met.utility == pytest.approx(r.node.last_report.metrics.utility)
    assert r.node.orch.pool.tasks["task0"].state is TaskState.COMPLETED

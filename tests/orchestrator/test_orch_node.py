"""The orchestrator node in-process: registration, signed reports, dispatch, dropout, bad input."""
from __future__ import annotations

import math
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from uav_crowd_msgs.msg import (AssignmentArray, Cell, EpisodeMetrics, PaymentArray, Task,
                                TaskArray, TaskOutcome, UavProfile, UavStatus)
from uav_crowd_msgs.srv import RegisterUav, SubmitTask

from edge_orchestrator.conversions import sign_outcome, sign_status, status_payload
from edge_orchestrator.core.credentials import CredentialAuthority, make_throwaway_secret
from edge_orchestrator.core.messages import Participant
from edge_orchestrator.core.task_pool import TaskState
from edge_orchestrator.node import OrchestratorNode
from orchestrator_helpers import NodeRig
from uav_crowd_common import names, qos

DEADLINE_S = 0.3


class Rig(NodeRig):
    """The node, a probe node that plays the UAVs, and helpers to drive them over ROS."""

    def __init__(self, ctx, spin_until, **params):
        params = {"heartbeat_deadline_s": DEADLINE_S, "dispatch_period_s": 600.0, "lockstep": False,
                  **params}
        self.node = OrchestratorNode(context=ctx, parameter_overrides=[
            Parameter(k, value=v) for k, v in params.items()])
        self.probe = rclpy.create_node("probe", context=ctx)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.node)
        self.ex.add_node(self.probe)
        self.spin_until = spin_until
        self.status_pub = self.probe.create_publisher(
            UavStatus, names.UAV_STATUS, qos.status(params["heartbeat_deadline_s"]))
        self.outcome_pub = self.probe.create_publisher(TaskOutcome, names.UAV_OUTCOME, qos.LOCKSTEP)
        self.got = {AssignmentArray: [], TaskArray: [], PaymentArray: [], EpisodeMetrics: []}
        for t, topic, prof in ((AssignmentArray, names.ORCH_ASSIGNMENTS, qos.LOCKSTEP),
                               (TaskArray, names.ORCH_TASKS, qos.LOCKSTEP),
                               (PaymentArray, names.ORCH_PAYMENTS, qos.EPISODE_RESULTS),
                               (EpisodeMetrics, names.ORCH_METRICS, qos.EPISODE_RESULTS)):
            self.probe.create_subscription(t, topic, self.got[t].append, prof)
        self.reg = self.probe.create_client(RegisterUav, names.SRV_REGISTER_UAV)
        self.sub = self.probe.create_client(SubmitTask, names.SRV_SUBMIT_TASK)
        self.parts: dict[str, Participant] = {}
        assert spin_until(self.ex, lambda: self.status_pub.get_subscription_count() > 0
                          and self.reg.service_is_ready() and self.sub.service_is_ready(), 10.0)

    @property
    def orch(self):
        return self.node.orch

    def call(self, client, req):
        fut = client.call_async(req)
        assert self.spin_until(self.ex, fut.done, 10.0)
        return fut.result()

    def register(self, uav_id, token=None, rep_prior=0.8, **profile):
        cred = self.node.issue_credential(uav_id)
        res = self.call(self.reg, RegisterUav.Request(
            profile=UavProfile(uav_id=uav_id, payload_capacity_kg=1.0, energy_capacity=200.0,
                               rep_prior=rep_prior, **profile),
            credential=cred.token if token is None else token))
        if res.accepted:
            self.parts[uav_id] = Participant(cred)
        return res

    def status_msg(self, uav_id, cell=(0, 0), energy=1.0, task_id="", sign=True):
        msg = UavStatus(uav_id=uav_id, cell=Cell(x=cell[0], y=cell[1]), energy=energy,
                        state=UavStatus.STATE_IDLE, task_id=task_id)
        return sign_status(msg, self.parts[uav_id]) if sign else msg

    def outcome_msg(self, uav_id, task_id, success=True, part=None):
        msg = TaskOutcome(uav_id=uav_id, task_id=task_id, success=success, steps=4,
                          energy_used=0.1, distance=4.0)
        return sign_outcome(msg, part or self.parts[uav_id])

    def send(self, pub, msg, done):
        """Publish until `done()` (the node's reaction) holds; reliable QoS delivers it once."""
        pub.publish(msg)
        assert self.spin_until(self.ex, done, 5.0)

    def send_status(self, msg):
        before = self.orch.registry.uavs[msg.uav_id].last_seq
        self.send(self.status_pub, msg, lambda: self.orch.registry.uavs[msg.uav_id].last_seq > before)

    def rejected_total(self):
        return sum(self.orch.rejections.values())

    def expect_rejected(self, pub, msg, reason):
        """The message is refused with `reason`, counted once, and changes nothing."""
        snap, count, total = self.orch.snapshot(), self.orch.rejections[reason], self.rejected_total()
        pub.publish(msg)
        assert self.spin_until(self.ex, lambda: self.rejected_total() > total, 5.0), reason
        assert self.orch.rejections[reason] == count + 1, (reason, dict(self.orch.rejections))
        assert self.orch.snapshot() == snap

    def submit(self, task_id, goal=(3, 3), **fields):
        task = Task(task_id=task_id, goal=Cell(x=goal[0], y=goal[1]), urgency=0.8,
                    payload_required_kg=0.0, deadline_tick=1000, value=1.0)
        for k, v in fields.items():
            setattr(task, k, v)
        return self.call(self.sub, SubmitTask.Request(task=task))



@pytest.fixture
def rig(make_rig):
    return lambda **params: make_rig(Rig, **params)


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
    ok = r.register("uav0", rep_prior=0.7)
    assert ok.accepted and ok.rep == pytest.approx(0.7)
    forged = CredentialAuthority(make_throwaway_secret()).issue("uav1", 0.0).token
    cases = [("bad_token", dict(uav_id="uav1", token=forged)),
             ("unsigned", dict(uav_id="uav1", token="")),
             ("id_mismatch", dict(uav_id="uav2", token=r.node.issue_credential("uav3").token)),
             ("duplicate_id", dict(uav_id="uav0", token=r.node.issue_credential("uav0").token)),
             ("bad_token", dict(uav_id="uav1", token="v1|uav1|0.0|abc|" + "0" * 64)),
             ("out_of_range", dict(uav_id="uav1", token=None, rep_prior=1.5)),
             ("non_finite", dict(uav_id="uav1", token=None, rep_prior=math.nan))]
    for reason, kw in cases:
        before = r.orch.rejections[reason]
        res = r.register(kw.pop("uav_id"), **kw)
        assert not res.accepted and reason in res.message
        assert r.orch.rejections[reason] == before + 1
    assert sorted(r.orch.registry.uavs) == ["uav0"]
    assert r.register("uav1").accepted     # still answering


def test_status_from_unknown_or_badly_signed_uav_rejected_and_counted(rig):
    r = rig()
    assert r.register("uav0").accepted
    good = r.status_msg("uav0", (2, 2))
    r.send_status(good)
    assert r.orch.registry.uavs["uav0"].status.cell == (2, 2)
    r.expect_rejected(r.status_pub, good, "replayed")
    stranger = Participant(CredentialAuthority(make_throwaway_secret()).issue("ghost", 0.0))
    r.expect_rejected(r.status_pub, sign_status(UavStatus(uav_id="ghost"), stranger), "unknown_uav")
    unsigned = r.status_msg("uav0", (3, 3), sign=False)
    unsigned.seq = 99
    r.expect_rejected(r.status_pub, unsigned, "unsigned")
    forged = r.status_msg("uav0", (3, 3))
    forged.cell.x = 4                       # altered after signing
    r.expect_rejected(r.status_pub, forged, "bad_signature")
    other = sign_status(UavStatus(uav_id="ghost", cell=Cell(x=1, y=1)), stranger)
    other.uav_id = "uav0"                   # someone else's signature under uav0's id
    r.expect_rejected(r.status_pub, other, "bad_signature")


def test_dispatch_assigns_and_only_the_assigned_uav_reports_outcome(rig):
    r = rig()
    for k in range(2):
        assert r.register(f"uav{k}").accepted
        r.send_status(r.status_msg(f"uav{k}", (k, 0)))
    res = r.submit("t0", goal=(5, 5))
    assert res.accepted and res.task_id == "t0"
    out = r.node.dispatch_round()
    assert len(out) == 1
    assert r.spin_until(r.ex, lambda: any(a.assignments for a in r.got[AssignmentArray]), 5.0)
    (a,) = [x for arr in r.got[AssignmentArray] for x in arr.assignments]
    assert a.task_id == "t0" and a.uav_id == out[0].uav_id and (a.goal.x, a.goal.y) == (5, 5)
    assert r.spin_until(r.ex, lambda: len(r.got[TaskArray]) >= 1, 5.0)
    (t,) = r.got[TaskArray][-1].tasks
    assert t.state == Task.TASK_ASSIGNED and t.assigned_uav == a.uav_id
    holder, other = a.uav_id, ({"uav0", "uav1"} - {a.uav_id}).pop()
    r.expect_rejected(r.outcome_pub, r.outcome_msg(other, "t0"), "not_assigned")
    msg = r.outcome_msg(holder, "t0")
    r.send(r.outcome_pub, msg, lambda: r.orch.pool.tasks["t0"].state is TaskState.COMPLETED)
    r.expect_rejected(r.outcome_pub, msg, "replayed")


def test_each_bad_input_over_ros_rejected_counted_and_node_keeps_answering(rig):
    r = rig()
    for k in range(2):
        assert r.register(f"uav{k}").accepted
        r.send_status(r.status_msg(f"uav{k}", (k, 0)))
    assert r.submit("t0").accepted
    r.node.dispatch_round()
    holder = r.orch.pool.tasks["t0"].uav
    other = ({"uav0", "uav1"} - {holder}).pop()
    sp, op = r.status_pub, r.outcome_pub
    r.expect_rejected(sp, r.status_msg("uav0", energy=math.nan), "non_finite")
    r.expect_rejected(sp, r.status_msg("uav0", energy=math.inf), "non_finite")
    r.expect_rejected(sp, r.status_msg("uav0", energy=1.5), "out_of_range")
    r.expect_rejected(sp, r.status_msg("uav0", cell=(99, 0)), "out_of_range")
    r.expect_rejected(sp, r.status_msg("uav0", cell=(-1, 0)), "out_of_range")
    r.expect_rejected(sp, UavStatus(uav_id="x" * 10_000, seq=1, signature="0" * 64), "oversized")
    r.expect_rejected(sp, r.status_msg(other, task_id="t0"), "not_assigned")
    r.expect_rejected(op, r.outcome_msg(holder, "nope"), "unknown_task")
    r.expect_rejected(op, r.outcome_msg(holder, "y" * 10_000), "oversized")
    bad = TaskOutcome(uav_id=holder, task_id="t0", success=True, energy_used=math.nan)
    r.expect_rejected(op, sign_outcome(bad, r.parts[holder]), "non_finite")
    stranger = Participant(CredentialAuthority(make_throwaway_secret()).issue("ghost", 0.0))
    r.expect_rejected(op, sign_outcome(TaskOutcome(uav_id="ghost", task_id="t0"), stranger),
                      "unknown_uav")
    snap = r.orch.snapshot()
    for reason, fields in [("oversized", dict(task_id="z" * 10_000)),
                           ("non_finite", dict(task_id="t1", urgency=math.nan)),
                           ("out_of_range", dict(task_id="t1", urgency=2.0)),
                           ("out_of_range", dict(task_id="t1", goal=(0, 500))),
                           ("out_of_range", dict(task_id="t1", deadline_tick=0)),
                           ("non_finite", dict(task_id="t1", value=math.inf)),
                           ("duplicate_id", dict(task_id="t0")),
                           ("out_of_range", dict(task_id="bad id!"))]:
        before = r.orch.rejections[reason]
        res = r.submit(**fields)
        assert not res.accepted and reason in res.message
        assert r.orch.rejections[reason] == before + 1
    assert r.orch.snapshot() == snap
    assert r.node.internal_errors == 0
    assert r.submit("t1").accepted                      # still answering, state intact
    assert r.orch.pool.tasks["t0"].state is TaskState.ASSIGNED


def _heartbeats(r, uav_ids, period=0.05):
    """A spin_until predicate wrapper that keeps uav_ids publishing status every period."""
    last = [0.0]

    def beat():
        if time.monotonic() - last[0] >= period:
            last[0] = time.monotonic()
            for u in uav_ids:
                r.status_pub.publish(r.status_msg(u, (0, 1)))
    return beat


def test_dropout_redispatches_once_and_returning_uav_gets_no_duplicate(rig):
    r = rig()
    for k in range(2):
        assert r.register(f"uav{k}").accepted
        r.send_status(r.status_msg(f"uav{k}", (k, 0)))
    assert r.submit("t0").accepted
    (first,) = r.node.dispatch_round()
    gone, stay = first.uav_id, ({"uav0", "uav1"} - {first.uav_id}).pop()
    beat = _heartbeats(r, [stay])
    # only `stay` reports now; the check timer must drop `gone` after the deadline
    assert r.spin_until(r.ex, lambda: (beat(), r.orch.monitor.is_dropped(gone))[1], 5.0)
    assert not r.orch.monitor.is_dropped(stay)
    task = r.orch.pool.tasks["t0"]
    assert task.state is TaskState.REASSIGNED and gone in task.excluded
    assert r.orch.settlements[-1].dropout and r.orch.settlements[-1].uav_id == gone
    # `gone` comes back, still naming its old task: heard again, but t0 is not its
    r.send_status(r.status_msg(gone, (0, 0), task_id="t0"))
    assert not r.orch.monitor.is_dropped(gone)
    (again,) = r.node.dispatch_round()
    assert again.uav_id == stay and again.task_id == "t0" and again.reassignment
    assert r.spin_until(r.ex, lambda: any(x.reassignment for arr in r.got[AssignmentArray]
                                          for x in arr.assignments), 5.0)
    beat = _heartbeats(r, [stay, gone])
    for _ in range(3):
        r.spin_until(r.ex, lambda: (beat(), False)[1], 0.1)
        assert r.node.dispatch_round() == []
    holders = [h.uav for h in task.history if h.state is TaskState.ASSIGNED]
    assert holders == [gone, stay]


def test_qos_liveliness_loss_drops_the_uav(rig, ros_context):
    r = rig(heartbeat_deadline_s=0.5)
    assert r.register("uav0").accepted
    uav = rclpy.create_node("uav0", context=ros_context)   # agent node named after its uav_id
    r.ex.add_node(uav)
    pub = uav.create_publisher(UavStatus, names.UAV_STATUS, qos.status(0.5))
    r.node.orch.monitor.deadline = 1e9     # only the QoS event may drop it
    assert r.spin_until(r.ex, lambda: pub.get_subscription_count() > 0, 5.0)
    pub.publish(r.status_msg("uav0", (1, 1)))
    assert r.spin_until(r.ex, lambda: "uav0" in r.node._live_watch, 5.0)
    r.ex.remove_node(uav)
    uav.destroy_node()
    assert r.spin_until(r.ex, lambda: r.orch.monitor.is_dropped("uav0"), 5.0)


def test_timer_dispatch_publishes_even_empty_rounds(rig):
    r = rig(dispatch_period_s=0.05)
    assert r.spin_until(r.ex, lambda: len(r.got[AssignmentArray]) >= 2 and r.got[TaskArray], 5.0)
    assert r.got[AssignmentArray][0].assignments == []


def test_episode_end_publishes_payments_and_metrics(rig):
    r = rig(seed=5)
    for k in range(2):
        assert r.register(f"uav{k}").accepted
        r.send_status(r.status_msg(f"uav{k}", (k, 0)))
    assert r.submit("t0").accepted
    (a,) = r.node.dispatch_round()
    r.send(r.outcome_pub, r.outcome_msg(a.uav_id, "t0"),
           lambda: r.orch.pool.tasks["t0"].state is TaskState.COMPLETED)
    r.expect_rejected(r.status_pub, r.status_msg("uav0", energy=math.nan), "non_finite")
    report = r.node.end_episode()
    assert r.spin_until(r.ex, lambda: r.got[PaymentArray] and r.got[EpisodeMetrics], 5.0)
    (pay,), (met,) = r.got[PaymentArray], r.got[EpisodeMetrics]
    (rec,) = pay.records
    assert rec.uav_id == a.uav_id and rec.task_id == "t0" and rec.payment > 0
    assert pay.total_payment == pytest.approx(rec.payment) and pay.episode == 0
    assert met.success == 1.0 and met.rejected_inputs == 1 and met.seed == 5
    assert met.method == "proposed" and met.utility == pytest.approx(report.metrics.utility)
    assert r.node.episode == 1 and r.orch.pool.tasks == {}

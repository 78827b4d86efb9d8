"""Facade: a whole episode, dropout re-dispatch exactly once, late outcomes refused."""
import pytest

from edge_orchestrator.core.dropout import DropoutParams
from edge_orchestrator.core.ledger import verify
from edge_orchestrator.core.task_pool import TaskState
from edge_orchestrator.core.validation import Rejected

from orchestrator_helpers import build


def test_episode_crowd_end_to_end(tmp_path):
    led = tmp_path / "L.jsonl"
    orch, parts = build(4, ledger_path=str(led))
    for k in range(4):
        orch.submit_task(f"t{k}", (10, k), 0.5 + k / 10, 0.0, 100, 1.0, 0.0)
    assigned = orch.dispatch_round(1.0)
    assert len(assigned) == 4
    assert len({a.task_id for a in assigned}) == 4 and len({a.uav_id for a in assigned}) == 4
    for a in assigned:
        p = parts[a.uav_id]
        orch.report_status(p.status((5, 0), 0.9, 0.0, task_id=a.task_id), 2.0)
        assert orch.pool.tasks[a.task_id].state is TaskState.IN_PROGRESS
    for k, a in enumerate(sorted(assigned, key=lambda a: a.uav_id)):
        s = orch.report_outcome(parts[a.uav_id].outcome(a.task_id, success=k < 3), 10.0 + k)
        assert s.payment is not None and s.contribution is not None
    rep = orch.end_episode(20.0, uav_steps=60)
    m = rep.metrics
    assert m.success == pytest.approx(0.75)
    assert m.reach_steps == pytest.approx((10 + 11 + 12 + 200) / 4)
    assert m.payment == pytest.approx(sum(rep.payments.values())) and m.gini is not None
    assert m.gini <= 0.2    # nominal defaults give a fair split
    assert m.energy_left == pytest.approx(0.9)
    assert verify(str(led)).ok and verify(str(led)).entries == 4
    hist = orch.pool.tasks[assigned[0].task_id].history
    assert [h.state for h in hist][:3] == [TaskState.QUEUED, TaskState.ASSIGNED, TaskState.IN_PROGRESS]


def test_same_seed_same_assignments():
    def run(seed):
        orch, _ = build(5, seed=seed)
        for k in range(5):
            orch.submit_task(f"t{k}", (8, k), 0.7, 0.0, 100, 1.0, 0.0)
        return [(a.uav_id, a.task_id) for a in orch.dispatch_round(1.0)]
    assert run(3) == run(3)


def test_centralized_mode_no_payments():
    orch, parts = build(2, mode="centralized")
    orch.submit_task("t0", (0, 1), 0.9, 0.0, 100, 1.0, 0.0)
    (a,) = orch.dispatch_round(1.0)
    assert a.uav_id == "uav0"   # nearest
    s = orch.report_outcome(parts["uav0"].outcome("t0", True), 3.0)
    assert s.payment is None
    m = orch.end_episode(5.0, uav_steps=3).metrics
    assert m.gini is None and m.payment == 0.0 and m.success == 1.0
    assert m.utility == pytest.approx(1.0)


def test_dropout_redispatch_exactly_once_and_no_duplicate_on_return():
    orch, parts = build(3, dropout=DropoutParams(deadline=3.0))
    orch.submit_task("t0", (0, 5), 0.9, 0.0, 100, 1.0, 0.0)
    (a,) = orch.dispatch_round(1.0)
    first = a.uav_id
    rep_before = orch.registry.uavs[first].status.rep
    others = [u for u in parts if u != first]
    for t in (1.0, 2.0, 3.0):
        for u in others:
            orch.heartbeat(parts[u].heartbeat(), t)
        assert orch.check_deadlines(t) == []
    assert orch.check_deadlines(3.5) == [first]
    assert orch.registry.uavs[first].status.rep < rep_before           # Eq. (3) penalty
    drop = orch.settlements[-1]
    assert drop.dropout and drop.contribution < 0                       # Eq. (2) indicator
    assert orch.pool.tasks["t0"].state is TaskState.REASSIGNED
    # the dropped UAV comes back before the re-dispatch: it must not get t0 again
    orch.report_status(parts[first].status((0, 5), 0.9, 0.0), 5.0)
    (b,) = orch.dispatch_round(5.0)
    assert b.task_id == "t0" and b.uav_id != first and b.reassignment
    assert orch.dispatch_round(6.0) == []                               # no duplicate
    with pytest.raises(Rejected) as exc:                                # late outcome refused
        orch.report_outcome(parts[first].outcome("t0", True), 6.0)
    assert exc.value.reason == "not_assigned"
    # second holder drops too: the single re-dispatch is used, the task fails
    second = b.uav_id
    third = next(u for u in others if u != second)
    orch.heartbeat(parts[third].heartbeat(), 6.0)
    assert orch.check_deadlines(7.0) == [second]                        # silent since 3.0
    assert orch.pool.tasks["t0"].state is TaskState.FAILED
    assert orch.dispatch_round(8.0) == []
    holders = [h.uav for h in orch.pool.tasks["t0"].history if h.state is TaskState.ASSIGNED]
    assert holders == [first, second]


def test_expired_tasks_free_their_uav():
    orch, parts = build(1)
    orch.submit_task("t0", (15, 15), 0.5, 0.0, 5, 1.0, 0.0)
    orch.dispatch_round(1.0)
    orch.dispatch_round(6.0)
    assert orch.pool.tasks["t0"].state is TaskState.EXPIRED
    assert orch.registry.uavs["uav0"].task_id is None
    with pytest.raises(Rejected):
        orch.report_outcome(parts["uav0"].outcome("t0", True), 7.0)


def test_illegal_transition_refused():
    orch, _ = build(1)
    orch.submit_task("t0", (1, 1), 0.5, 0.0, 50, 1.0, 0.0)
    task = orch.pool.tasks["t0"]
    with pytest.raises(Rejected) as exc:
        orch.pool.transition(task, TaskState.COMPLETED, 1.0, None, "x")
    assert exc.value.reason == "illegal_transition" and task.state is TaskState.QUEUED


def test_gating_changes_who_is_chosen():
    from edge_orchestrator.core.dispatch import DispatchParams
    picks = {}
    for gating in (True, False):
        orch, parts = build(2, dispatch=DispatchParams(gating=gating, rep_threshold=0.5))
        orch.registry.uavs["uav0"].status.rep = 0.1   # nearest but unreliable
        counts = []
        for r in range(30):
            orch.submit_task(f"t{r}", (0, 1), 0.9, 0.0, 100, 1.0, float(r))
            (a,) = orch.dispatch_round(float(r))
            counts.append(a.uav_id)
            orch.report_outcome(parts[a.uav_id].outcome(a.task_id, True), float(r))
            orch.registry.uavs["uav0"].status.rep = 0.1
        picks[gating] = counts.count("uav0")
    assert picks[True] == 0 and picks[False] > 5


def test_signed_info_fields_validated_and_outcome_dropout_redispatches():
    orch, parts = build(2)
    orch.submit_task("t0", (0, 5), 0.9, 0.0, 100, 1.0, 0.0, region_radius=1.5)
    assert orch.pool.tasks["t0"].region_radius == 1.5
    (a,) = orch.dispatch_round(1.0)
    p = parts[a.uav_id]
    with pytest.raises(Rejected) as exc:
        orch.report_status(p.sign({"kind": "status", "cell": [0, 0], "energy": 0.5, "payload": 0.0,
                                   "available": True, "tick": -1}), 1.0)
    assert exc.value.reason == "out_of_range"
    with pytest.raises(Rejected) as exc:
        orch.report_outcome(p.sign({"kind": "outcome", "task_id": "t0", "success": True,
                                    "collision": False, "dropout": True}), 2.0)
    assert exc.value.reason == "bad_type"
    s = orch.report_outcome(p.sign({"kind": "outcome", "task_id": "t0", "success": False,
                                    "collision": False, "dropout": True, "steps": 7}), 2.0)
    assert s.dropout and orch.pool.tasks["t0"].state is TaskState.REASSIGNED
    # it names its old task afterwards: heard, the stale task ignored; it never gets t0 again
    orch.report_status(p.status((0, 0), 0.5, 0.0, "t0"), 3.0)
    (b,) = orch.dispatch_round(3.0)
    assert b.uav_id != a.uav_id and b.reassignment
    assert orch.end_episode(4.0).metrics.c_col == 0 and orch.uav_steps_reported == 7

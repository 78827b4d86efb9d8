"""Core switch redispatch_failed: a failed outcome re-queues the task once; expected outcomes."""
import pytest

from edge_orchestrator.core.credentials import make_throwaway_secret
from edge_orchestrator.core.messages import Participant
from edge_orchestrator.core.orchestrator import Orchestrator, OrchestratorConfig
from edge_orchestrator.core.registry import UavProfile
from edge_orchestrator.core.task_pool import TaskState

from orchestrator_helpers import build


def _fail_then_succeed(orch, parts):
    """t0 fails with its first UAV, then (if re-queued) goes to the other one and succeeds."""
    orch.submit_task("t0", (5, 5), 0.8, 0.0, 100, 1.0, 0.0)
    (a,) = orch.dispatch_round(1.0)
    first = a.uav_id
    s = orch.report_outcome(parts[first].outcome("t0", success=False), 3.0)
    again = orch.dispatch_round(4.0)
    trail = [(first, s.success, s.payment, s.rep)]
    if again:
        (b,) = again
        s2 = orch.report_outcome(parts[b.uav_id].outcome("t0", success=False), 6.0)
        trail.append((b.uav_id, b.reassignment, s2.success, s2.payment, s2.rep))
    return trail


def test_failed_outcome_requeued_once_and_failing_uav_excluded():
    orch, parts = build(2, redispatch_failed=True)
    trail = _fail_then_succeed(orch, parts)
    task = orch.pool.tasks["t0"]
    assert len(trail) == 2
    first, (second, reassigned, *_rest) = trail[0][0], trail[1]
    assert second != first and reassigned
    assert first in task.excluded and task.reassign_count == 1
    # the budget is spent: the second failure is final
    assert task.state is TaskState.FAILED
    assert orch.registry.uavs[first].task_id is None and orch.settlements[0].success is False
    assert orch.dispatch_round(7.0) == []


def test_switch_off_keeps_failure_terminal():
    orch, parts = build(2)
    assert len(_fail_then_succeed(orch, parts)) == 1
    assert orch.pool.tasks["t0"].state is TaskState.FAILED


def test_expected_outcomes_only_uavs_holding_a_task():
    orch, parts = build(3)
    orch.submit_task("t0", (5, 5), 0.8, 0.0, 100, 1.0, 0.0)
    (a,) = orch.dispatch_round(1.0)
    assert orch.expected_outcomes(["uav0", "uav1", "uav2", "ghost"]) == [a.uav_id]
    assert orch.expected_outcomes([]) == []
    orch.report_outcome(parts[a.uav_id].outcome("t0", success=True), 2.0)
    assert orch.expected_outcomes(["uav0", "uav1", "uav2"]) == []


@pytest.mark.parametrize("flag", [True, False])
def test_success_unaffected_by_switch(flag):
    orch, parts = build(1, redispatch_failed=flag)
    orch.submit_task("t0", (5, 5), 0.8, 0.0, 100, 1.0, 0.0)
    (a,) = orch.dispatch_round(1.0)
    orch.report_outcome(parts[a.uav_id].outcome("t0", success=True), 2.0)
    assert orch.pool.tasks["t0"].state is TaskState.COMPLETED

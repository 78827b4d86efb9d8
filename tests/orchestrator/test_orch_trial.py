"""Sampling for rep (issue 13): every participant tried once (trial_after) and probation that
sends the least-known gated UAV (probation_pick "fewest"); both read outcome counts only."""
import numpy as np
import pytest

from edge_orchestrator.core.credentials import make_throwaway_secret
from edge_orchestrator.core.dispatch import DispatchParams, attractiveness, dispatch_decision
from edge_orchestrator.core.messages import Participant
from edge_orchestrator.core.orchestrator import Orchestrator, OrchestratorConfig
from edge_orchestrator.core.registry import UavProfile

from uav_crowd_common.seeding import rng_for


def _join(orch, uid, prior, cell=(0, 0)):
    cred = orch.issue_credential(uid, 0.0)
    orch.register(uid, UavProfile(rep_prior=prior), cred.token, 0.0)
    part = Participant(cred)
    orch.report_status(part.status(cell, 1.0, 0.0), 0.0)
    return part


def _args(rep, feasible):
    n, m = feasible.shape
    return np.ones(m), np.ones((n, m)), np.asarray(rep, dtype=np.float64), np.ones(m), feasible


def test_an_untried_uav_enters_eq11_as_if_its_rep_were_one():
    args = _args([0.5, 0.9], np.ones((2, 1), dtype=bool))
    p = DispatchParams(gamma=4.0, rep_threshold=0.3, trial_after=1)
    a = attractiveness(*args, p, outcomes=np.array([0, 3]))
    assert a[:, 0].tolist() == pytest.approx([1.0, 0.9 ** 4])      # untried: 1^gamma
    a = attractiveness(*args, p, outcomes=np.array([1, 3]))
    assert a[:, 0].tolist() == pytest.approx([0.5 ** 4, 0.9 ** 4])  # tried once: its own rep
    off = attractiveness(*args, DispatchParams(gamma=4.0, rep_threshold=0.3), outcomes=np.array([0, 3]))
    assert off[:, 0].tolist() == pytest.approx([0.5 ** 4, 0.9 ** 4])
    assert attractiveness(*args, p)[0, 0] == pytest.approx(0.5 ** 4)   # no counts (the oracle): off
    nogate = DispatchParams(gamma=4.0, gating=False, trial_after=1)
    assert attractiveness(*args, nogate, outcomes=np.array([0, 3]))[:, 0].tolist() == [1.0, 1.0]


def test_probation_fewest_sends_the_gated_uav_with_the_fewest_outcomes():
    # task 0 only the gated UAVs 0 and 1 can take (UAV 2 cannot carry it); task 1 has UAV 2
    feasible = np.array([[True, True], [True, True], [False, True]])
    args = _args([0.6, 0.4, 0.95], feasible)
    judged, outcomes = np.array([True, True, True]), np.array([9, 4, 7])
    best = DispatchParams(gamma=4.0, rep_threshold=0.8, gate_fallback=True)
    fewest = DispatchParams(gamma=4.0, rep_threshold=0.8, gate_fallback=True, probation_pick="fewest")
    a = attractiveness(*args, best, judged, outcomes=outcomes)
    assert a[:2, 0].tolist() == pytest.approx([0.6 ** 4, 0.4 ** 4])   # Eq. (11) prefers UAV 0
    a = attractiveness(*args, fewest, judged, outcomes=outcomes)
    assert a[:2, 0].tolist() == pytest.approx([0.0, 0.4 ** 4])        # the least known: UAV 1
    assert a[:, 1].tolist() == pytest.approx([0.0, 0.0, 0.95 ** 4])   # ungated tasks unchanged
    got = [dispatch_decision(np.zeros((3, 2)), np.ones(3), np.array([1.0, 1.0, 0.0]), np.full(3, 100.0),
                             np.array([0.6, 0.4, 0.95]), np.array([[5, 5], [5, 6]]), np.array([0.5, 0.0]),
                             np.ones(2), np.ones(2), np.ones(2, dtype=bool), fewest, rng_for(s, 0, "t"),
                             judged=judged, outcomes=outcomes)[:2].tolist() for s in range(20)]
    assert all(g[0] == -1 and g[1] == 0 for g in got)                  # always UAV 1 on task 0


def test_trial_sends_an_under_declared_uav_once_then_the_gate_judges_it():
    cfg = OrchestratorConfig(dispatch=DispatchParams(rep_threshold=0.7, gamma=4.0, trial_after=1))
    orch = Orchestrator(cfg, make_throwaway_secret(), 0)
    part = _join(orch, "uav0", prior=0.5)              # under the gate by its declared prior
    orch.submit_task("t0", (5, 5), 0.8, 0.0, 100, 1.0, 0.0)
    (a,) = orch.dispatch_round(1.0)                    # untried: tried anyway
    orch.report_outcome(part.outcome("t0", success=False), 2.0)
    orch.submit_task("t1", (5, 5), 0.8, 0.0, 100, 1.0, 2.0)
    assert orch.dispatch_round(3.0) == []              # one outcome: judged by its rep, 0.4
    paper = Orchestrator(OrchestratorConfig(dispatch=DispatchParams(rep_threshold=0.7, gamma=4.0)),
                         make_throwaway_secret(), 0)
    _join(paper, "uav0", prior=0.5)
    paper.submit_task("t0", (5, 5), 0.8, 0.0, 100, 1.0, 0.0)
    assert paper.dispatch_round(1.0) == []             # without the trial it never flies


def test_bad_trial_fields_are_refused_naming_the_field():
    with pytest.raises(ValueError, match="trial_after"):
        DispatchParams(trial_after=-1)
    with pytest.raises(ValueError, match="trial_after"):
        DispatchParams(trial_after=1.5)
    with pytest.raises(ValueError, match="probation_pick"):
        DispatchParams(probation_pick="worst")

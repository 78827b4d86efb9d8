"""Campaign cores (issue 13): rejoin keeps rep, dispatch rules, the oracle, the Eq. (14) trails."""
import numpy as np
import pytest

from edge_orchestrator.core.credentials import make_throwaway_secret
from edge_orchestrator.core.dispatch import (NO_TASK, DispatchParams, attractiveness,
                                             centralized_assign, dispatch_decision, travel_distance)
from edge_orchestrator.core.lockstep import lockstep_config, next_episode, open_campaign
from edge_orchestrator.core.messages import Participant
from edge_orchestrator.core.orchestrator import Orchestrator, OrchestratorConfig
from edge_orchestrator.core.registry import UavProfile
from edge_orchestrator.core.trail import RegionTrail
from edge_orchestrator.core.validation import Rejected

from uav_crowd_common.seeding import rng_for

from orchestrator_helpers import build


def _rejoin(orch, uid, prior=0.8, cell=(0, 0)):
    cred = orch.issue_credential(uid, 0.0)
    orch.register(uid, UavProfile(rep_prior=prior), cred.token, 0.0)
    part = Participant(cred)
    orch.report_status(part.status(cell, 1.0, 0.0), 0.0)
    return part


def test_registration_after_new_episode_keeps_learned_rep_and_takes_new_key():
    orch, parts = build(1)
    orch.submit_task("t0", (5, 5), 0.8, 0.0, 100, 1.0, 0.0)
    (a,) = orch.dispatch_round(1.0)
    s = orch.report_outcome(parts["uav0"].outcome("t0", success=False), 3.0)
    assert s.rep == pytest.approx(0.8 * 0.8)     # Eq. (3), eta 0.2, r_hat 0
    orch.new_episode(0.0)
    new = _rejoin(orch, "uav0", prior=0.99)      # a higher declared prior changes nothing
    assert orch.registry.uavs["uav0"].status.rep == pytest.approx(0.64)
    assert orch.registry.uavs["uav0"].profile.rep_prior == 0.99
    # the old credential's key no longer verifies; the new one does (its seq starts afresh)
    with pytest.raises(Rejected):
        orch.report_status(parts["uav0"].status((1, 0), 1.0, 0.0), 1.0)
    orch.report_status(new.status((1, 0), 1.0, 0.0), 1.0)


def test_second_registration_in_one_episode_is_refused():
    orch, _ = build(1)
    cred = orch.issue_credential("uav0", 0.0)
    with pytest.raises(Rejected) as e:    # no new_episode: a duplicate, as before
        orch.register("uav0", UavProfile(), cred.token, 0.0)
    assert e.value.field == "uav_id"
    orch.new_episode(0.0)
    _rejoin(orch, "uav0")
    with pytest.raises(Rejected) as e:    # rejoining is allowed once per episode
        orch.register("uav0", UavProfile(), orch.issue_credential("uav0", 0.0).token, 0.0)
    assert e.value.field == "uav_id" and orch.rejections["duplicate_id"] >= 2


def test_next_episode_reseeds_like_a_fresh_facade():
    cfg = lockstep_config(16, 50, 8, "crowd", True, True)
    orch = open_campaign(cfg, make_throwaway_secret())
    ep = next_episode(orch, 7, 3)
    assert ep.episode == 3 and ep.tick == 0 and ep.orch is orch
    assert orch.rng.random() == rng_for(7, 3, "orchestrator").random()


def test_lockstep_config_takes_dispatch_fields_and_eta():
    cfg = lockstep_config(16, 50, 8, "crowd", True, True, eta=0.3, rep_threshold=0.6,
                          rule="random", pheromone="uav_region")
    assert cfg.incentives.eta == 0.3 and cfg.dispatch.rep_threshold == 0.6
    assert cfg.dispatch.rule == "random" and cfg.dispatch.pheromone == "uav_region"
    base = lockstep_config(16, 50, 8, "crowd", True, True)
    assert base.dispatch == DispatchParams(gating=True, action_set=8)   # defaults unchanged
    with pytest.raises(ValueError, match="rule"):
        DispatchParams(rule="vickrey")
    with pytest.raises(ValueError, match="pheromone"):
        DispatchParams(pheromone="edge")
    with pytest.raises(ValueError, match="region_cells"):
        DispatchParams(region_cells=0)


def _decide(params, rep, rng, n=4, m=2):
    cells = np.array([[i, 0] for i in range(n)])
    return dispatch_decision(cells, np.ones(n), np.ones(n), np.full(n, 200.0), rep,
                             np.array([[10, 10]] * m), np.zeros(m), np.ones(m), np.ones(m),
                             np.ones(m, dtype=bool), params, rng)


def test_random_rule_ignores_rep_and_gate():
    rep = np.array([0.0, 0.0, 1.0, 1.0])     # the gate would exclude UAVs 0 and 1
    counts = np.zeros(4)
    rng = np.random.default_rng(1)
    for _ in range(400):
        counts += _decide(DispatchParams(rule="random"), rep, rng) != NO_TASK
    assert counts.min() > 150 and counts.max() < 250   # each sent about half the time
    gated = np.zeros(4)
    for _ in range(50):
        gated += _decide(DispatchParams(), rep, rng) != NO_TASK
    assert gated[:2].sum() == 0


def test_nearest_rule_is_the_centralized_baseline():
    rep = np.ones(4)
    got = _decide(DispatchParams(rule="nearest"), rep, np.random.default_rng(0))
    cells = np.array([[i, 0] for i in range(4)])
    dist = travel_distance(cells, np.array([[10, 10]] * 2))
    want = centralized_assign(dist, np.ones((4, 2), dtype=bool), np.ones(2))
    assert got.tolist() == want.tolist() == [NO_TASK, NO_TASK, 1, 0]


def test_trails_remember_failures_per_region_and_per_uav():
    p = DispatchParams(pheromone="region", region_cells=4, kappa_f=0.05)   # < rho_t * tau0
    t = RegionTrail(p)
    t.update((1, 1), "a", True)
    t.update((9, 9), "a", False)
    assert t.value((2, 3), "b") > p.tau0 > t.value((8, 8), "b")   # same region, any UAV
    assert t.value((15, 0), "a") == p.tau0
    e = RegionTrail(DispatchParams(pheromone="uav_region", region_cells=4, kappa_f=0.0))
    e.update((1, 1), "a", False)
    m = e.matrix(["a", "b"], [(1, 1), (12, 12)])
    assert m.shape == (2, 2) and m[0, 0] < m[1, 0] == m[0, 1] == p.tau0


def test_attractiveness_takes_an_edge_trail():
    p = DispatchParams()
    tau = np.array([[1.0, 2.0], [3.0, 4.0]])
    a = attractiveness(tau, np.ones((2, 2)), np.ones(2), np.ones(2), np.ones((2, 2), bool), p)
    assert a.tolist() == tau.tolist()
    col = attractiveness(np.array([1.0, 2.0]), np.ones((2, 2)), np.ones(2), np.ones(2),
                         np.ones((2, 2), bool), p)
    assert col.tolist() == [[1.0, 2.0], [1.0, 2.0]]


def _sends_of_a_failing_uav(pheromone: str, episodes: int = 40) -> tuple:
    """uav0 always fails, uav1 always delivers; one task per episode; gating off (rep unused)."""
    cfg = OrchestratorConfig(dispatch=DispatchParams(pheromone=pheromone, gating=False,
                                                     kappa_f=0.0, rho_t=0.5))
    orch = Orchestrator(cfg, make_throwaway_secret(), 0)
    sent = {"uav0": 0, "uav1": 0}
    for k in range(episodes):
        orch.new_episode(0.0)
        parts = {u: _rejoin(orch, u, cell=(0, 0)) for u in ("uav0", "uav1")}
        orch.submit_task("t0", (8, 8), 0.8, 0.0, 100, 1.0, 0.0)
        (a,) = orch.dispatch_round(1.0)
        sent[a.uav_id] += 1
        orch.report_outcome(parts[a.uav_id].outcome("t0", success=a.uav_id == "uav1"), 2.0)
        orch.end_episode(2.0, 0)
    return sent, orch


def test_uav_region_trail_persists_across_episodes_and_steers_away():
    sent, orch = _sends_of_a_failing_uav("uav_region")
    assert orch.trail.value((8, 8), "uav1") > 1.0 > orch.trail.value((8, 8), "uav0")
    assert sent["uav0"] <= 4
    # the paper's per-task tau starts every episode at tau0: it cannot steer (about half each)
    sent_task, orch_task = _sends_of_a_failing_uav("task")
    assert orch_task.trail is None and 10 <= sent_task["uav0"] <= 30


def test_oracle_replaces_rep_in_eq11_only():
    secret = make_throwaway_secret()
    cfg = OrchestratorConfig(dispatch=DispatchParams(rep_threshold=0.5))
    orch = Orchestrator(cfg, secret, 0, oracle={"uav0": 0.1, "uav1": 0.9})
    parts = {u: _rejoin(orch, u, prior=1.0) for u in ("uav0", "uav1")}
    for k in range(20):   # by rep alone (both 1.0) uav0 would be sent about half the time
        orch.submit_task(f"t{k}", (5, 5), 0.8, 0.0, 100, 1.0, 0.0)
        got = orch.dispatch_round(1.0)
        assert [x.uav_id for x in got] == ["uav1"]
        orch.report_outcome(parts["uav1"].outcome(f"t{k}", success=True), 2.0)
    assert orch.registry.uavs["uav0"].status.rep == 1.0    # learned rep untouched by the oracle


def test_gate_after_judges_a_uav_only_once_it_has_outcomes():
    cfg = OrchestratorConfig(dispatch=DispatchParams(rep_threshold=0.7, gate_after=2))
    orch = Orchestrator(cfg, make_throwaway_secret(), 0)
    part = _rejoin(orch, "uav0", prior=0.5)          # under-declared: below the gate
    for k in range(2):   # untried, so not judged yet: it is sent, and fails twice
        orch.submit_task(f"t{k}", (5, 5), 0.8, 0.0, 100, 1.0, 0.0)
        (a,) = orch.dispatch_round(1.0)
        orch.report_outcome(part.outcome(f"t{k}", success=False), 2.0)
    assert orch.registry.uavs["uav0"].outcomes == 2
    orch.new_episode(0.0)
    part = _rejoin(orch, "uav0", prior=0.5)
    assert orch.registry.uavs["uav0"].outcomes == 2   # carried across the rejoin
    orch.submit_task("t9", (5, 5), 0.8, 0.0, 100, 1.0, 0.0)
    assert orch.dispatch_round(1.0) == []             # judged now: rep 0.32 < 0.7
    paper = Orchestrator(OrchestratorConfig(dispatch=DispatchParams(rep_threshold=0.7)),
                         make_throwaway_secret(), 0)
    _rejoin(paper, "uav0", prior=0.5)
    paper.submit_task("t0", (5, 5), 0.8, 0.0, 100, 1.0, 0.0)
    assert paper.dispatch_round(1.0) == []            # gate_after 0: the prior alone shuts it out
    with pytest.raises(ValueError, match="gate_after"):
        DispatchParams(gate_after=-1)


def test_gate_fallback_sends_a_gated_uav_only_to_a_task_no_ungated_one_can_take():
    rep = np.array([0.2, 0.9])
    feasible = np.array([[True, True], [False, True]])    # task 0: only the gated UAV 0
    args = (np.ones(2), np.ones((2, 2)), rep, np.ones(2), feasible)
    strict = attractiveness(*args, DispatchParams(rep_threshold=0.5))
    loose = attractiveness(*args, DispatchParams(rep_threshold=0.5, gate_fallback=True))
    assert strict[0].tolist() == [0.0, 0.0]
    assert loose[0, 0] == pytest.approx(0.2 ** 2) and loose[0, 1] == 0.0   # task 1 has UAV 1


def test_probation_wait_holds_the_fallback_until_the_task_has_waited():
    rep = np.array([0.2, 0.9])
    feasible = np.array([[True, True], [False, True]])
    args = (np.ones(2), np.ones((2, 2)), rep, np.ones(2), feasible)
    p = DispatchParams(rep_threshold=0.5, gate_fallback=True, probation_wait=20)
    assert attractiveness(*args, p, waited=np.array([19, 0]))[0, 0] == 0.0
    assert attractiveness(*args, p, waited=np.array([20, 0]))[0, 0] == pytest.approx(0.2 ** 2)
    with pytest.raises(ValueError, match="probation_wait"):
        DispatchParams(probation_wait=-1)


def test_a_gated_uav_is_readmitted_on_probation_and_its_rep_recovers():
    cfg = OrchestratorConfig(dispatch=DispatchParams(rep_threshold=0.7, gate_fallback=True,
                                                     probation_wait=5))
    orch = Orchestrator(cfg, make_throwaway_secret(), 0)
    part = _rejoin(orch, "uav0", prior=0.5)               # gated from registration
    orch.submit_task("t0", (5, 5), 0.8, 0.0, 100, 1.0, 0.0)
    assert orch.dispatch_round(4.0) == []                  # waited 4 < 5 ticks: not yet
    (a,) = orch.dispatch_round(5.0)                        # no ungated UAV came: probation
    assert a.uav_id == "uav0"
    orch.report_outcome(part.outcome("t0", success=True), 6.0)
    assert orch.registry.uavs["uav0"].status.rep == pytest.approx(0.6)   # Eq. (3) moved it
    orch.submit_task("t1", (5, 5), 0.8, 0.0, 100, 1.0, 6.0)
    assert orch.dispatch_round(10.0) == []                 # the wait counts from t1's submission
    assert len(orch.dispatch_round(11.0)) == 1

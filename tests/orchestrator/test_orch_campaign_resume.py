"""Eq. (3)'s averaging start, and what a campaign's orchestrator rebuilds from its ledger."""
import json

import pytest

from edge_orchestrator.core.credentials import CredentialAuthority, make_throwaway_secret
from edge_orchestrator.core.incentives import IncentiveParams, reliability_rate, reliability_update
from edge_orchestrator.core.ledger import campaign_genesis, verify
from edge_orchestrator.core.lockstep import dispatch_fields, lockstep_config, open_campaign

from orchestrator_helpers import build


def test_the_paper_rate_is_constant_and_the_schedule_averages_first():
    paper = IncentiveParams(eta=0.25)
    assert [reliability_rate(n, paper) for n in (1, 2, 50)] == [0.25] * 3
    p = IncentiveParams(eta=0.1, eta_n0=2.0)
    assert [reliability_rate(n, p) for n in (1, 3, 8, 9, 100)] == [1 / 3, 1 / 5, 0.1, 0.1, 0.1]
    rep, outcomes = 0.5, [True, False, True, True]
    for n, ok in enumerate(outcomes, start=1):
        rep = reliability_update(rep, ok, False, False, reliability_rate(n, p))
    # the running mean, the declared prior weighing as n0 = 2 outcomes
    assert rep == pytest.approx((2 * 0.5 + 3) / (2 + 4))
    with pytest.raises(ValueError, match="eta_n0"):
        IncentiveParams(eta_n0=-1.0)


def test_the_facade_learns_by_the_schedule_from_outcomes_only():
    orch, parts = build(1, incentives=IncentiveParams(eta=0.1, eta_n0=1.0))
    for k, ok in enumerate((False, True, True)):
        orch.submit_task(f"t{k}", (5, 5), 0.5, 0.0, 100, 1.0, float(10 * k))
        (a,) = orch.dispatch_round(float(10 * k))
        s = orch.report_outcome(parts["uav0"].outcome(a.task_id, success=ok), float(10 * k + 1))
    assert s.rep == pytest.approx((0.8 + 2) / (1 + 3))   # prior 0.8 as one outcome, then 0, 1, 1


def _campaign(path, secret, campaign="c1"):
    cfg = lockstep_config(16, 50, 8, "crowd", True, True, str(path), campaign_id=campaign,
                          pheromone="uav_region")
    return open_campaign(cfg, CredentialAuthority(secret))


def test_a_resumed_campaign_rebuilds_rep_outcomes_and_its_trail_from_the_ledger(tmp_path):
    from edge_orchestrator.core.messages import Participant
    from edge_orchestrator.core.registry import UavProfile

    secret, path = make_throwaway_secret(), tmp_path / "l.jsonl"
    orch = _campaign(path, secret)
    parts = {}
    for i in range(2):
        cred = orch.issue_credential(f"uav_{i}", 0.0)
        orch.register(f"uav_{i}", UavProfile(rep_prior=0.9), cred.token, 0.0)
        parts[i] = Participant(cred)
        orch.report_status(parts[i].status((i, 0), 1.0, 0.0), 0.0)
    for k, goal in enumerate(((3, 3), (12, 12))):
        orch.submit_task(f"t{k}", goal, 0.5, 0.0, 100, 1.0, 0.0)
    for a in orch.dispatch_round(1.0):
        i = int(a.uav_id[-1])
        orch.report_outcome(parts[i].outcome(a.task_id, success=i == 0), 2.0)
    entries = [json.loads(line) for line in path.read_text().splitlines()]
    assert {(e["uav"], tuple(e["goal"]), e["delivered"]) for e in entries} == {
        (s.uav_id, tuple(orch.pool.tasks[s.task_id].goal), s.success) for s in orch.settlements}
    again = _campaign(path, secret)
    assert again.trail.tau == orch.trail.tau and again.trail.tau
    assert again.resumed_rep == {u: r.status.rep for u, r in orch.registry.uavs.items()}
    assert again._resumed_outcomes == {u: r.outcomes for u, r in orch.registry.uavs.items()}
    # the node binds the genesis to the operator secret: under another secret, refused at line 1
    other = CredentialAuthority(make_throwaway_secret()).bind("c1")
    assert other != CredentialAuthority(secret).bind("c1")
    bad = verify(str(path), campaign_genesis(other))
    assert not bad.ok and bad.bad_line == 1 and "another operator secret" in bad.reason


@pytest.mark.parametrize("text,field", [("[1]", "dispatch: must be a JSON object"),
                                        ('{"gating": false}', "dispatch: must be"),
                                        ('{"gamma": -1}', "dispatch: gamma"), ("{", "dispatch: not")])
def test_the_dispatch_parameter_is_refused_naming_the_field(text, field):
    with pytest.raises(ValueError, match=field):
        dispatch_fields(text)
    assert dispatch_fields('{"rep_threshold": 0.8, "pheromone": "uav_region"}')["rep_threshold"] == 0.8

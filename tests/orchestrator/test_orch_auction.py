"""Sealed-bid auction (edge_orchestrator.core.auction): window, weighting, forfeit, refusals."""
import numpy as np
import pytest

from edge_orchestrator.core.auction import (LATE_BID, NO_TASK, REAUCTION_LOOP, BidProposal,
                                            SealedBidAuction, auction_assign)
from edge_orchestrator.core.credentials import make_throwaway_secret
from edge_orchestrator.core.dispatch import DispatchParams
from edge_orchestrator.core.messages import Participant
from edge_orchestrator.core.orchestrator import Orchestrator, OrchestratorConfig
from edge_orchestrator.core.registry import UavProfile
from edge_orchestrator.core.validation import Rejected


def test_lowest_reliability_weighted_bid_wins():
    a = SealedBidAuction(window=2, gamma=2.0)
    notice = a.open("t0", 10.0)
    assert (notice.closes_at, notice.round) == (12.0, 0)
    a.bid(BidProposal("t0", "near", 4.0), 10.0)      # nearer but unreliable: 4 / 0.5^2 = 16
    a.bid(BidProposal("t0", "far", 6.0), 11.0)       # 6 / 0.9^2 = 7.4
    assert a.close_due(11.0, {"near": 0.5, "far": 0.9}) == {}   # window still open
    assert a.close_due(12.0, {"near": 0.5, "far": 0.9}) == {"t0": "far"}
    b = SealedBidAuction(window=0, gamma=0.0)        # without rep the nearer one wins
    b.open("t0", 0.0)
    b.bid(BidProposal("t0", "near", 4.0), 0.0)
    b.bid(BidProposal("t0", "far", 6.0), 0.0)
    assert b.close_due(0.0, {"near": 0.5, "far": 0.9}) == {"t0": "near"}


def test_bids_outside_the_protocol_are_refused_and_counted():
    a = SealedBidAuction(window=1)
    a.open("t0", 0.0)
    a.bid(BidProposal("t0", "u0", 3.0), 0.0)
    with pytest.raises(Rejected, match="already bid"):
        a.bid(BidProposal("t0", "u0", 1.0), 1.0)
    with pytest.raises(Rejected, match="closed") as late:
        a.bid(BidProposal("t0", "u1", 1.0), 2.0)
    assert late.value.reason == LATE_BID
    with pytest.raises(Rejected, match="no open notice"):
        a.bid(BidProposal("t9", "u1", 1.0), 0.0)
    with pytest.raises(Rejected, match="cost"):
        a.bid(BidProposal("t0", "u2", float("nan")), 0.0)
    assert sum(a.refusals.values()) == 3      # the bad cost is the check's own refusal
    with pytest.raises(ValueError, match="window"):
        SealedBidAuction(window=-1)


def test_forfeit_reauctions_exactly_once_then_refuses_the_loop():
    a = SealedBidAuction(window=0)
    a.open("t0", 0.0)
    a.bid(BidProposal("t0", "u0", 1.0), 0.0)
    a.bid(BidProposal("t0", "u1", 2.0), 0.0)
    assert a.close_due(0.0, {"u0": 1.0, "u1": 1.0}) == {"t0": "u0"}
    again = a.forfeit("t0", "u0", 1.0)
    assert again.round == 1 and again.excluded == {"u0"}
    with pytest.raises(Rejected, match="forfeited"):
        a.bid(BidProposal("t0", "u0", 0.5), 1.0)     # the forfeiting UAV cannot bid again
    a.bid(BidProposal("t0", "u1", 2.0), 1.0)
    assert a.close_due(1.0, {"u0": 1.0, "u1": 1.0}) == {"t0": "u1"}
    with pytest.raises(Rejected, match="after its one re-auction") as loop:
        a.forfeit("t0", "u1", 2.0)
    assert loop.value.reason == REAUCTION_LOOP and a.refusals[REAUCTION_LOOP] == 1
    assert "t0" not in a.notices and "t0" not in a.awarded     # dropped, not looping
    with pytest.raises(Rejected, match="re-auctioned once"):
        a.open("t0", 3.0)
    with pytest.raises(Rejected, match="not awarded"):
        a.forfeit("t0", "u1", 3.0)


def test_an_auction_nobody_bid_in_uses_no_round():
    a = SealedBidAuction(window=0)
    a.open("t0", 0.0)
    assert a.close_due(0.0, {}) == {"t0": None}
    assert a.open("t0", 1.0).round == 0


def test_auction_assign_is_conflict_free_in_urgency_order():
    cost = np.array([[1.0, 1.0], [2.0, 3.0]])
    feasible = np.ones((2, 2), dtype=bool)
    out = auction_assign(cost, feasible, np.array([0.2, 0.9]), np.ones(2), 2.0)
    assert out.tolist() == [1, 0]          # the urgent task 1 takes UAV 0 first
    out = auction_assign(cost, feasible, np.array([0.2, 0.9]), np.array([0.1, 1.0]), 2.0)
    assert out.tolist() == [0, 1]          # UAV 0's weighted bid 100 loses task 1
    assert auction_assign(np.zeros((0, 2)), np.zeros((0, 2), bool), np.ones(2), np.ones(0), 2.0).size == 0
    assert (auction_assign(cost, ~feasible, np.ones(2), np.ones(2), 2.0) == NO_TASK).all()


def test_orchestrator_rule_auction_awards_after_the_window_to_the_reliable_uav():
    cfg = OrchestratorConfig(dispatch=DispatchParams(rule="auction", bid_window=2, gamma=2.0,
                                                     rep_threshold=0.3))
    orch = Orchestrator(cfg, make_throwaway_secret(), 0)
    for uid, prior, cell in (("uav0", 0.5, (4, 4)), ("uav1", 0.95, (2, 2))):
        cred = orch.issue_credential(uid, 0.0)
        orch.register(uid, UavProfile(rep_prior=prior), cred.token, 0.0)
        orch.report_status(Participant(cred).status(cell, 1.0, 0.0), 0.0)
    orch.submit_task("t0", (5, 5), 0.8, 0.0, 100, 1.0, 0.0)
    assert orch.dispatch_round(1.0) == []            # bids are still being taken
    (a,) = orch.dispatch_round(2.0)
    assert a.uav_id == "uav1"    # 3 moves / 0.95^2 = 3.3 beats 1 move / 0.5^2 = 4

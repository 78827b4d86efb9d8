"""Sealed-bid task auction (issue 13): a dispatch rule beside Algorithm 3. No rclpy.

The shape of Open-RMF's task dispatcher: the orchestrator broadcasts a `BidNotice` for a
task; each UAV that can take it answers with one sealed `BidProposal`, its planned route
cost; bids are taken for `window` ticks after the notice; at the close the lowest
reliability-weighted bid wins,

    weighted_i = cost_i / rep_i^gamma        (gamma as in Eq. (11); rep_i from Eq. (3)),

so of two UAVs with the same route the more reliable one wins, and a reliable UAV beats an
unreliable one that is somewhat nearer. Ties go to the lower UAV order. The winner may
forfeit the award: the task is then re-auctioned exactly once, the forfeiting UAV excluded;
a second forfeit of the same task is refused (counted, the task fails), so a task can never
loop between auctions.

`auction_assign` is the close of one round over many tasks (tasks in decreasing urgency, each
to the lowest weighted bid of the UAVs still free): the orchestrator's rule "auction"
(dispatch.py), where the bid of an idle UAV is its travel distance to the goal (the cost its
route planner would price) and the window is `DispatchParams.bid_window`.
"""
from __future__ import annotations

import collections
import math
from dataclasses import dataclass, field

import numpy as np

from .validation import (BAD_TYPE, DUPLICATE_ID, ILLEGAL_TRANSITION, UNKNOWN_TASK, Rejected,
                         check_id, check_real, check_time)

REAUCTION_LOOP = "reauction_loop"   # a task forfeited again after its one re-auction
LATE_BID = "late_bid"               # a bid after the window closed
NO_TASK = -1


@dataclass(frozen=True)
class BidNotice:
    task_id: str
    opened_at: float
    closes_at: float
    round: int = 0                      # 0: first auction, 1: its one re-auction
    excluded: frozenset = frozenset()   # UAVs that forfeited it


@dataclass(frozen=True)
class BidProposal:
    task_id: str
    uav_id: str
    cost: float      # planned route cost (moves), >= 0


def weighted_bid(cost, rep, gamma: float):
    """cost / rep^gamma (inf where rep is 0 and gamma > 0): the lowest of them wins."""
    rep, cost = np.asarray(rep, dtype=np.float64), np.asarray(cost, dtype=np.float64)
    if gamma == 0:    # rep does not count
        return cost * np.ones_like(rep)
    with np.errstate(divide="ignore"):
        return np.where(rep > 0, cost / rep ** gamma, np.inf)


def auction_assign(cost: np.ndarray, feasible: np.ndarray, urgency: np.ndarray, rep: np.ndarray,
                   gamma: float) -> np.ndarray:
    """Close one round: (N, m) bids `cost` of UAV i for task j (only `feasible` pairs bid);
    tasks in decreasing urgency (ties: lower index) each go to the lowest weighted bid of the
    UAVs still free (ties: lower index). (N,) task index or NO_TASK."""
    n, m = cost.shape
    out = np.full(n, NO_TASK, dtype=np.int64)
    if n == 0 or m == 0:
        return out
    w = np.where(feasible, weighted_bid(cost, np.asarray(rep)[:, None], gamma), np.inf)
    free = np.ones(n, dtype=bool)
    for j in np.argsort(-np.asarray(urgency), kind="stable"):
        col = np.where(free, w[:, j], np.inf)
        i = int(np.argmin(col))
        if col[i] < np.inf:
            out[i], free[i] = j, False
            if not free.any():
                break
    return out


@dataclass
class SealedBidAuction:
    """The bidding protocol for single tasks: notices, sealed bids in a window, awards,
    forfeits with exactly one re-auction. `refusals[reason]` counts what was refused."""

    window: int = 1
    gamma: float = 2.0
    notices: dict = field(default_factory=dict)      # task_id -> open BidNotice
    bids: dict = field(default_factory=dict)         # task_id -> {uav_id: cost}
    rounds: dict = field(default_factory=dict)       # task_id -> auctions held so far
    awarded: dict = field(default_factory=dict)      # task_id -> (uav_id, BidNotice)
    refusals: collections.Counter = field(default_factory=collections.Counter)

    def __post_init__(self):
        if isinstance(self.window, bool) or not isinstance(self.window, int) or self.window < 0:
            raise ValueError(f"window: must be an int >= 0 (ticks), got {self.window!r}")
        if not (math.isfinite(self.gamma) and self.gamma >= 0):
            raise ValueError(f"gamma: must be finite and >= 0, got {self.gamma!r}")

    def _refuse(self, reason: str, fld: str, message: str):
        self.refusals[reason] += 1
        raise Rejected(reason, fld, message)

    def open(self, task_id: str, now: float, excluded=frozenset()) -> BidNotice:
        """Broadcast a notice; bids are taken until now + window."""
        check_id("task_id", task_id)
        now = check_time("now", now)
        if task_id in self.notices or task_id in self.awarded:
            self._refuse(DUPLICATE_ID, "task_id", f"{task_id!r} is already being auctioned")
        k = self.rounds.get(task_id, 0)
        if k >= 2:
            self._refuse(REAUCTION_LOOP, "task_id", f"{task_id!r} was already re-auctioned once")
        notice = BidNotice(task_id, now, now + self.window, k, frozenset(excluded))
        self.notices[task_id], self.bids[task_id], self.rounds[task_id] = notice, {}, k + 1
        return notice

    def bid(self, proposal: BidProposal, now: float) -> None:
        """One sealed bid per UAV per notice, within the window, not from an excluded UAV."""
        now = check_time("now", now)
        notice = self.notices.get(proposal.task_id)
        if notice is None:
            self._refuse(UNKNOWN_TASK, "task_id", f"no open notice for {proposal.task_id!r}")
        check_id("uav_id", proposal.uav_id)
        check_real("cost", proposal.cost, 0.0, 1e9)
        if now > notice.closes_at:
            self._refuse(LATE_BID, "now", f"the window of {notice.task_id!r} closed at {notice.closes_at}")
        if proposal.uav_id in notice.excluded:
            self._refuse(BAD_TYPE, "uav_id", f"{proposal.uav_id} forfeited {notice.task_id!r}")
        if proposal.uav_id in self.bids[notice.task_id]:
            self._refuse(DUPLICATE_ID, "uav_id", f"{proposal.uav_id} already bid on {notice.task_id!r}")
        self.bids[notice.task_id][proposal.uav_id] = float(proposal.cost)

    def close_due(self, now: float, rep: dict) -> dict:
        """Close every notice whose window has passed: task_id -> winning uav_id, or None
        where nobody bid (the task stays with the caller, e.g. to be opened again later)."""
        now = check_time("now", now)
        out = {}
        for task_id in sorted(t for t, n in self.notices.items() if now >= n.closes_at):
            notice, bids = self.notices.pop(task_id), self.bids.pop(task_id)
            uavs = sorted(bids)
            if not uavs:
                self.rounds[task_id] -= 1      # an auction nobody bid in is not a round used
                out[task_id] = None
                continue
            w = weighted_bid([bids[u] for u in uavs], [rep.get(u, 0.0) for u in uavs], self.gamma)
            if not np.isfinite(w).any():
                self.rounds[task_id] -= 1
                out[task_id] = None
                continue
            winner = uavs[int(np.argmin(w))]
            self.awarded[task_id] = (winner, notice)
            out[task_id] = winner
        return out

    def forfeit(self, task_id: str, uav_id: str, now: float) -> BidNotice:
        """The winner gives the award back: the task's one re-auction opens (the forfeiting
        UAV, and any earlier one, excluded). A second forfeit is a re-auction loop: refused,
        counted, and the task is dropped from the auction (the caller fails it)."""
        held = self.awarded.get(task_id)
        if held is None or held[0] != uav_id:
            self._refuse(ILLEGAL_TRANSITION, "task_id", f"{task_id!r} is not awarded to {uav_id}")
        del self.awarded[task_id]
        if self.rounds[task_id] >= 2:
            self._refuse(REAUCTION_LOOP, "task_id",
                         f"{task_id!r} forfeited again after its one re-auction")
        return self.open(task_id, now, held[1].excluded | {uav_id})

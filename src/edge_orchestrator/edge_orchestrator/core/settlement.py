"""Settling one (UAV, task) allocation: Algorithm 1 steps 5-10 and the Eq. (14) update."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from .dispatch import DispatchParams, pheromone_update
from .incentives import IncentiveParams, contribution, payment, reliability_rate, reliability_update
from .ledger import Ledger


@dataclass(frozen=True, slots=True)   # slots: a long operations run keeps thousands
class Settlement:
    uav_id: str
    task_id: str
    time: float
    success: bool
    collision: bool
    dropout: bool
    distance: float               # d_i: moves from the UAV's cell at assignment to the goal
    energy_used: float            # e_i: normalized battery drop since assignment
    contribution: Optional[float]  # C_i (None in centralized mode)
    rep: float                    # rep_i after Eq. (3)
    payment: Optional[float]      # R_i (None in centralized mode)


def settle(rec, task, now: float, d: float, e: float, success: bool, collision: bool,
           dropout: bool, crowd: bool, dp: DispatchParams, ip: IncentiveParams,
           ledger: Optional[Ledger]) -> Settlement:
    """Contribution (2), reliability (3), payment (4), record L, and task pheromone (14).

    Centralized mode only settles the task: no reliability, no payment, no record."""
    task.pheromone = pheromone_update(task.pheromone, success and not collision, dp)
    if not crowd:
        return Settlement(rec.uav_id, task.task_id, now, success, collision, dropout, d, e,
                          None, rec.status.rep, None)
    c = contribution(d, e, task.urgency, success, collision, dropout, ip)
    rec.status.rep = reliability_update(rec.status.rep, success, collision, dropout,
                                        reliability_rate(rec.outcomes + 1, ip))   # its n-th outcome
    r = payment(c, rec.status.rep, ip)
    if ledger is not None:
        ledger.append(uav=rec.uav_id, task=task.task_id, time=now, rep=rec.status.rep,
                      goal=task.goal, delivered=success and not collision,
                      contribution=c, payment=r)
    return Settlement(rec.uav_id, task.task_id, now, success, collision, dropout, d, e, c,
                      rec.status.rep, r)

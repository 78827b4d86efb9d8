"""Operations mode's metrics (issue 13 item 5): THE one place each is computed. No rclpy.

An operations run is one long lockstep episode with a task stream; at its end the facade's task
pool and settlements (each task settled by Eqs. (2)-(4) when its outcome came) give:
  delivered_per_1000_ticks  tasks delivered x 1000 / ticks run
  deadline_miss_rate        of the tasks whose fate is known (delivered, failed for good, or
                            their deadline passed within the run), the share not delivered in
                            time; a task still open at the end and not yet due is censored
  latency_p50/p95_ticks     delivered_at - created_at (arrival -> delivered) over delivered tasks
  utilisation               UAV-ticks holding a task (dispatch -> outcome, release or expiry,
                            from the tasks' histories) / (UAVs x ticks run)
  payments_over_time, gini_over_time  sum of R_i and Eq. (6) Gini of the per-UAV cumulative
                            payments at the end of each of WINDOWS equal windows of the run
  handbacks                 tasks handed back unfinished for energy (issue 29), re-dispatched
Both drivers (the runner and the orchestrator node) call `ops_metrics` on the same facade state.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Optional

import numpy as np

from .incentives import gini
from .task_pool import TaskState

WINDOWS = 10   # points of the payments / Gini series


@dataclass(frozen=True)
class OpsMetrics:
    ticks: int
    arrived: int
    delivered: int
    missed: int
    delivered_per_1000_ticks: float
    deadline_miss_rate: Optional[float]    # None: no task's fate known yet
    latency_p50_ticks: Optional[float]     # None: nothing delivered
    latency_p95_ticks: Optional[float]
    utilisation: float
    payments_total: float
    gini: float
    window_ends: tuple
    payments_over_time: tuple
    gini_over_time: tuple
    handbacks: int = 0

    def to_dict(self) -> dict:
        d = asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}


def busy_ticks(tasks, t_end: float) -> float:
    """UAV-ticks spent holding a task: from each ASSIGNED entry of its history to the next
    entry that takes it from the UAV (in_progress keeps it held); a task_pool.Done knows its own."""
    busy = 0.0
    for task in tasks:
        if not hasattr(task, "history"):
            busy += task.busy
            continue
        since = None
        for e in task.history:
            if e.state is TaskState.ASSIGNED:
                since = e.time
            elif since is not None and e.state is not TaskState.IN_PROGRESS:
                busy, since = busy + e.time - since, None
        if since is not None:
            busy += t_end - since
    return busy


def ops_metrics(tasks, settlements, uav_ids, t_end: float, eps: float = 1e-9,
                handbacks: int = 0) -> OpsMetrics:
    """The metrics of an operations run that ended at tick t_end (module docstring).
    tasks: the pool's (TaskPool.all: Tasks and Done records); settlements: the facade's, in
    order; uav_ids: the registered UAVs."""
    ticks = max(int(t_end), 1)
    delivered = [t for t in tasks if t.state is TaskState.COMPLETED]
    missed = [t for t in tasks if t.state is not TaskState.COMPLETED
              and (t.state is TaskState.FAILED or t.due_at <= t_end)]
    known = len(delivered) + len(missed)
    lat = np.array([t.delivered_at - t.created_at for t in delivered], dtype=np.float64)
    ends = tuple(int(round(ticks * (w + 1) / WINDOWS)) for w in range(WINDOWS))
    ids = sorted(uav_ids)
    paid = {u: np.zeros(WINDOWS) for u in ids}
    for s in settlements:
        if s.payment is not None and s.uav_id in paid:
            paid[s.uav_id][np.searchsorted(ends, s.time):] += s.payment   # in every window from its own
    cum = np.array([paid[u] for u in ids]).reshape(len(ids), WINDOWS)
    return OpsMetrics(
        ticks=ticks, arrived=len(tasks), delivered=len(delivered), missed=len(missed),
        delivered_per_1000_ticks=1000.0 * len(delivered) / ticks,
        deadline_miss_rate=(len(missed) / known) if known else None,
        latency_p50_ticks=float(np.percentile(lat, 50)) if lat.size else None,
        latency_p95_ticks=float(np.percentile(lat, 95)) if lat.size else None,
        utilisation=busy_ticks(tasks, float(t_end)) / (max(len(ids), 1) * ticks),
        payments_total=float(cum[:, -1].sum()) if ids else 0.0,
        gini=gini(cum[:, -1], eps) if ids else 0.0,
        window_ends=ends,
        payments_over_time=tuple(float(v) for v in cum.sum(axis=0)),
        gini_over_time=tuple(gini(cum[:, w], eps) for w in range(WINDOWS)), handbacks=int(handbacks))


def facade_ops_metrics(orch, t_end: float) -> OpsMetrics:
    """ops_metrics of a facade whose episode ended at t_end (after end_episode)."""
    return ops_metrics(orch.pool.all(), orch.settlements, list(orch.registry.uavs),
                       t_end, orch.config.incentives.eps, orch.handbacks)


def mean_ops(runs) -> dict:
    """Mean of each figure over several runs' OpsMetrics (None where no run has it); counts summed."""
    out = {}
    for key in ("delivered_per_1000_ticks", "deadline_miss_rate", "latency_p50_ticks",
                "latency_p95_ticks", "utilisation", "payments_total", "gini"):
        vals = [getattr(r, key) for r in runs if getattr(r, key) is not None]
        out[key] = float(np.mean(vals)) if vals else None
    out["delivered"] = int(sum(r.delivered for r in runs))
    out["arrived"] = int(sum(r.arrived for r in runs))
    for key in ("payments_over_time", "gini_over_time"):   # per window, the mean over runs
        out[key] = np.mean([getattr(r, key) for r in runs], axis=0).tolist()
    return out


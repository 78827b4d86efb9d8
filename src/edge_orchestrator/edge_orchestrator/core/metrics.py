"""THE episode metrics of the project (Table 3). Batch evaluator, world node and
orchestrator node all import this module; nothing else defines these numbers.

From one episode's raw counts:
    Success          S      = delivered tasks / tasks in the episode
    ReachSteps       T_reach = mean over tasks of the delivery step (t_max for a task
                              not delivered; steps are clipped to t_max)
    Coll(event/step) C_evt  = collision events / UAV-steps flown (0 when nothing flew)
    C_col                   = number of collision events (Table 3: sum_t 1[collision at t])
    EnergyLeft       E_left = mean normalized energy left (0..1) of the UAVs that flew a
                              task; 1.0 when no UAV flew (nothing was spent)
    V_task                  = sum of the values of the delivered tasks
    Payment          P      = Eq. (5) total payment; 0 for centralized baselines
    Gini             G      = Eq. (6) over the participants' payments; None for
                              centralized (rendered "–" in CSV, "not applicable")
    Utility          U      = Eq. (1): V_task - lambda_col C_col - lambda_pay P
    Rejections              = inputs the orchestrator refused this episode (not a paper field)
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from .incentives import gini as gini_eq6
from .incentives import platform_utility, total_payment

METRIC_FIELDS = ("Success", "Utility", "Payment", "Gini", "Coll(event/step)", "ReachSteps",
                 "EnergyLeft")
EXTRA_FIELDS = ("V_task", "C_col", "Rejections")
CSV_FIELDS = METRIC_FIELDS + EXTRA_FIELDS
NOT_APPLICABLE = "–"
_ATTR = {"Success": "success", "Utility": "utility", "Payment": "payment", "Gini": "gini",
         "Coll(event/step)": "coll_per_step", "ReachSteps": "reach_steps",
         "EnergyLeft": "energy_left", "V_task": "v_task", "C_col": "c_col",
         "Rejections": "rejections"}


@dataclass(frozen=True)
class EpisodeMetrics:
    success: float
    utility: float
    payment: float
    gini: Optional[float]
    coll_per_step: float
    reach_steps: float
    energy_left: float
    v_task: float
    c_col: float
    rejections: int = 0

    def to_csv_row(self) -> dict:
        """{CSV field name: value} in CSV_FIELDS order; Gini None -> "–"."""
        row = {}
        for name in CSV_FIELDS:
            v = getattr(self, _ATTR[name])
            row[name] = NOT_APPLICABLE if v is None else v
        return row

    @staticmethod
    def attr_of(field_name: str) -> str:
        """Attribute name for a CSV field name, e.g. "Coll(event/step)" -> "coll_per_step"."""
        return _ATTR[field_name]


def compute_episode_metrics(*, delivery_steps: Sequence[Optional[float]], collision_events: int,
                            uav_steps: int, energy_left: Sequence[float],
                            payments: Optional[Sequence[float]],
                            task_values: Optional[Sequence[float]] = None, t_max: int = 200,
                            lambda_col: float = 1.0, lambda_pay: float = 0.1,
                            eps: float = 1e-9, rejections: int = 0) -> EpisodeMetrics:
    """Metrics of one episode (definitions in the module docstring).

    delivery_steps: one entry per task in the episode, the step it was delivered or None.
    task_values: per task (default 1.0 each). energy_left: one per UAV that flew a task.
    payments: per participating UAV, or None for a centralized baseline (P = 0, Gini None)."""
    n = len(delivery_steps)
    if n < 1:
        raise ValueError("delivery_steps must hold at least one task")
    if t_max < 1:
        raise ValueError(f"t_max must be >= 1, got {t_max}")
    if collision_events < 0 or uav_steps < 0:
        raise ValueError("collision_events and uav_steps must be >= 0")
    values = np.ones(n) if task_values is None else np.asarray(task_values, dtype=np.float64)
    if values.shape != (n,):
        raise ValueError(f"task_values must have {n} entries, got {values.shape}")
    delivered = np.array([s is not None for s in delivery_steps])
    steps = np.array([t_max if s is None else min(float(s), t_max) for s in delivery_steps])
    for name, arr in (("delivery_steps", steps), ("task_values", values)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite")
    e = np.asarray(energy_left, dtype=np.float64)
    if e.size and (not np.all(np.isfinite(e)) or e.min() < 0 or e.max() > 1):
        raise ValueError("energy_left must be in [0, 1]")
    v_task = float(values[delivered].sum())
    c_col = float(collision_events)
    if payments is None:
        p_total, g = 0.0, None
    else:
        p_total = total_payment(payments)
        g = gini_eq6(payments, eps) if len(payments) else 0.0
        if not math.isfinite(p_total):
            raise ValueError("payments must be finite")
    return EpisodeMetrics(
        success=float(delivered.mean()),
        utility=float(platform_utility(v_task, c_col, p_total, lambda_col, lambda_pay)),
        payment=p_total,
        gini=g,
        coll_per_step=float(collision_events / uav_steps) if uav_steps else 0.0,
        reach_steps=float(steps.mean()),
        energy_left=float(e.mean()) if e.size else 1.0,
        v_task=v_task,
        c_col=c_col,
        rejections=int(rejections),
    )


def format_table(episodes: Sequence[EpisodeMetrics], labels: Optional[Sequence[str]] = None) -> str:
    """A plain-text table of per-episode metrics (METRIC_FIELDS) with a mean row."""
    labels = list(labels) if labels is not None else [f"episode {k}" for k in range(len(episodes))]
    width = max([len("mean"), *map(len, labels)])

    def cell(v) -> str:
        return f"{NOT_APPLICABLE:>16}" if v is None else f"{v:>16.3f}"

    lines = [" " * width + "".join(f"{f:>16}" for f in METRIC_FIELDS)]
    for label, m in zip(labels, episodes):
        lines.append(f"{label:<{width}}" + "".join(cell(getattr(m, _ATTR[f])) for f in METRIC_FIELDS))
    if episodes:
        means = []
        for f in METRIC_FIELDS:
            vals = [getattr(m, _ATTR[f]) for m in episodes if getattr(m, _ATTR[f]) is not None]
            means.append(float(np.mean(vals)) if vals else None)
        lines.append(f"{'mean':<{width}}" + "".join(cell(v) for v in means))
    return "\n".join(lines)

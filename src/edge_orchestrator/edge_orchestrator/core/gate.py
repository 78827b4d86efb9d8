"""Reliability gating of Eq. (11) and whom it lets be tried (DispatchParams fields).

The gate drops UAVs with rep_i < rep_threshold; with gate_after = n it judges a UAV only
once it has n settled outcomes (`judged`). rep_i is learned (Eq. 3) only from the UAVs that
dispatch sends, so two rules decide who is tried, both from outcome counts, never the truth:

- trial_after = n: a UAV with fewer than n settled outcomes enters Eq. (11) as if rep_i = 1.
  Without it a reliable UAV whose owner under-declared (prior 0.5: 0.5^gamma = 0.06 of a
  trusted UAV's weight at gamma 4) is hardly ever sent, and its rep stays its wrong prior.
- probation (gate_fallback, probation_wait): a task no ungated idle UAV can take, open for
  probation_wait ticks, may go to a gated UAV; probation_pick "best" keeps Eq. (11)'s
  rep_i^gamma among them, "fewest" only the gated UAVs with the fewest outcomes (the one
  whose rep says least), so the gate does not freeze rep at the failure that shut a UAV out.
"""
from __future__ import annotations

import numpy as np


def trial_rep(rep: np.ndarray, params, outcomes: np.ndarray | None) -> np.ndarray:
    """rep as Eq. (11) reads it: 1 for a UAV with fewer than trial_after outcomes (gating on)."""
    rep = np.asarray(rep, dtype=np.float64)
    if not (params.gating and params.trial_after) or outcomes is None:
        return rep
    return np.where(np.asarray(outcomes) < params.trial_after, 1.0, rep)


def gate(a: np.ndarray, rep: np.ndarray, params, judged: np.ndarray | None,
         waited: np.ndarray | None, outcomes: np.ndarray | None) -> np.ndarray:
    """A_ij of the UAVs the gate lets through, gated UAVs' on the tasks probation opens."""
    passed = rep >= params.rep_threshold
    gated = np.where((passed if judged is None else passed | ~judged)[:, None], a, 0.0)
    if params.gate_fallback:   # probation: a task no ungated idle UAV can take goes to the gated
        orphan = ~(gated > 0).any(axis=0)   # ones, once it has waited probation_wait ticks
        if waited is not None:
            orphan &= np.asarray(waited) >= params.probation_wait
        gated[:, orphan] = a[:, orphan]
        if params.probation_pick == "fewest" and outcomes is not None and orphan.any():
            gated[:, orphan] = fewest(a[:, orphan], np.asarray(outcomes))
    return gated


def fewest(a: np.ndarray, outcomes: np.ndarray) -> np.ndarray:
    """Per task (column), only the UAVs with the fewest settled outcomes among those that
    can take it keep their A_ij."""
    n = np.where(a > 0, outcomes[:, None], np.iinfo(np.int64).max)
    return np.where(n == n.min(axis=0, keepdims=True), a, 0.0)

"""Incentive and reliability update, Algorithm 1: Eqs. (2)-(6) and platform utility (1).

Normalizers of Eq. (2) (the paper's monotone phi):
    phi_d(d) = min(d / d_max, 1)   with reward_distance=True (default, as the paper writes it)
    phi_d(d) = 1 - min(d / d_max, 1) with reward_distance=False (rewards proximity)
    phi_e(e) = min(e / e_max, 1)   (energy spent, normalized battery units)
Choice: as written, phi_d rewards the distance flown to the task. We keep that: it pays
the effort of a UAV sent far (the dispatcher, not the UAV, chooses who goes far, since
eta prefers near UAVs), and it evens payments out across UAVs that drew far and near
tasks, which is what keeps the payment Gini low. The flag gives the alternative.

Defaults (nominal: most tasks succeed, few collisions/dropouts):
    w_d = 0.2, w_e = 0.2, w_u = 0.3, w_s = 1.0, w_c = 1.0, w_drop = 1.0
    d_max = 2 * 16 (twice the default grid side), e_max = 1.0
    eta (reliability rate of Eq. (3)) = 0.2, eta_n0 = 0 (the paper's constant rate; see
    reliability_rate for the averaging start, an option)
    R_base = 1.0, alpha = 1.0, beta = 0.5, sigma = tanh
R_base carries most of each payment, so at nominal the successful participants are paid
within ~20% of each other (Gini well under 0.2); alpha <= R_base keeps every R_i >= 0.
    lambda_col = 1.0, lambda_pay = 0.1, eps = 1e-9
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np


@dataclass(frozen=True)
class IncentiveParams:
    w_d: float = 0.2
    w_e: float = 0.2
    w_u: float = 0.3
    w_s: float = 1.0
    w_c: float = 1.0
    w_drop: float = 1.0
    d_max: float = 32.0
    e_max: float = 1.0
    reward_distance: bool = True
    eta: float = 0.2             # reliability update rate of Eq. (3), in (0, 1]
    eta_n0: float = 0.0          # > 0: Eq. (3) averages the first outcomes (reliability_rate)
    r_base: float = 1.0
    alpha: float = 1.0           # payment sensitivity to contribution, Eq. (4)
    beta: float = 0.5            # payment sensitivity to reliability, Eq. (4)
    sigma: str = "tanh"          # "tanh" or "clip" (clipped linear to [-1, 1])
    lambda_col: float = 1.0
    lambda_pay: float = 0.1
    eps: float = 1e-9

    def __post_init__(self):
        for name in ("w_d", "w_e", "w_u", "w_s", "w_c", "w_drop", "r_base", "alpha", "beta",
                     "lambda_col", "lambda_pay"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v!r}")
        if not (self.d_max > 0 and self.e_max > 0):
            raise ValueError("d_max and e_max must be > 0")
        if not 0.0 < self.eta <= 1.0:
            raise ValueError(f"eta must be in (0, 1], got {self.eta!r}")
        if not (math.isfinite(self.eta_n0) and self.eta_n0 >= 0):
            raise ValueError(f"eta_n0 must be finite and >= 0, got {self.eta_n0!r}")
        if self.sigma not in ("tanh", "clip"):
            raise ValueError(f"sigma must be 'tanh' or 'clip', got {self.sigma!r}")
        if not self.eps > 0:
            raise ValueError("eps must be > 0")


def phi_d(d: float, p: IncentiveParams) -> float:
    """Distance normalizer of Eq. (2) (see module doc for the reward_distance choice)."""
    x = min(max(d, 0.0) / p.d_max, 1.0)
    return x if p.reward_distance else 1.0 - x


def phi_e(e: float, p: IncentiveParams) -> float:
    """Energy normalizer of Eq. (2): min(e / e_max, 1)."""
    return min(max(e, 0.0) / p.e_max, 1.0)


def contribution(d: float, e: float, urgency: float, success: bool, collision: bool,
                 dropout: bool, p: IncentiveParams) -> float:
    """Eq. (2): C_i = w_d phi_d(d) + w_e phi_e(e) + w_u u_j + w_s 1[success] - w_c 1[collision] - w_drop 1[dropout]."""
    return (p.w_d * phi_d(d, p) + p.w_e * phi_e(e, p) + p.w_u * urgency
            + p.w_s * float(success) - p.w_c * float(collision) - p.w_drop * float(dropout))


def reliability_rate(n: int, p: IncentiveParams) -> float:
    """The rate of Eq. (3) at a UAV's n-th settled outcome (n >= 1): eta_n = max(eta, 1 / (n0 + n)).

    n0 = 0 (eta_n0, the default) is the paper's constant eta. With n0 > 0 the first outcomes
    are averaged: while 1 / (n0 + n) > eta, rep after n outcomes is the running mean
    (n0 rep_prior + sum of r_hat) / (n0 + n), the declared prior weighing as n0 outcomes;
    then Eq. (3) goes on as the paper's exponential average with rate eta. Only outcomes move
    rep; the schedule reads nothing else. Tried for issue 13's rep error (a constant 0.25
    moves rep a quarter of the way on the first outcome already) and not used by default:
    on the campaign sweeps it never beat the constant rate (the gate then stops sending a UAV
    as soon as its mean dips under the threshold, freezing rep just under it; the error is
    mostly UAVs with 1-4 outcomes: docs/campaigns.md, `campaign_quality.py --sweep schedule`)."""
    if p.eta_n0 <= 0:
        return p.eta
    return max(p.eta, 1.0 / (p.eta_n0 + max(int(n), 1)))


def reliability_update(rep: float, success: bool, collision: bool, dropout: bool,
                       eta: float) -> float:
    """Eq. (3): rep <- (1 - eta) rep + eta r_hat, r_hat = 1[success](1 - 1[collision])(1 - 1[dropout]);
    eta: the rate of this outcome (reliability_rate)."""
    r_hat = float(success) * (1.0 - float(collision)) * (1.0 - float(dropout))
    return (1.0 - eta) * rep + eta * r_hat


def sigma(x: float, kind: str = "tanh") -> float:
    """The bounded sigma of Eq. (4): tanh, or linear clipped to [-1, 1]."""
    return math.tanh(x) if kind == "tanh" else min(max(x, -1.0), 1.0)


def payment(c: float, rep: float, p: IncentiveParams) -> float:
    """Eq. (4): R_i = R_base + alpha * sigma(C_i) + beta * rep_i."""
    return p.r_base + p.alpha * sigma(c, p.sigma) + p.beta * rep


def total_payment(payments: Sequence[float]) -> float:
    """Eq. (5): P = sum over participating UAVs S of R_i."""
    return float(np.sum(np.asarray(payments, dtype=np.float64)))


def gini(payments: Sequence[float], eps: float = 1e-9) -> float:
    """Eq. (6): G = sum_i sum_k |R_i - R_k| / (2 |S| sum_i R_i + eps)."""
    r = np.asarray(payments, dtype=np.float64)
    if r.size == 0:
        return 0.0
    return float(np.abs(r[:, None] - r[None, :]).sum() / (2.0 * r.size * r.sum() + eps))


def platform_utility(v_task: float, c_col: float, p_total: float, lambda_col: float,
                     lambda_pay: float) -> float:
    """Eq. (1): U = V_task - lambda_col * C_col - lambda_pay * P."""
    return v_task - lambda_col * c_col - lambda_pay * p_total

"""The shaped navigation reward of Section 5.2, computed from a BatchWorld StepInfo."""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class RewardWeights:
    """Weights of r_t (fixed in a run and reported, as Table 2 asks).

    w_succ: paid once on reaching the target. w_step: paid by every step a UAV acts.
    w_col: per collision event (obstacle entry attempt). w_energy: per unit of normalized
    energy drained (a full battery costs w_energy). w_restricted: per restricted-cell entry
    (attempt in hard mode, entry in penalty mode); 0 leaves the paper's four terms.
    shaping: coefficient of the optional potential-based term (0 = off); gamma its discount.
    """

    w_succ: float = 10.0
    w_step: float = 0.05
    w_col: float = 1.0
    w_energy: float = 1.0
    w_restricted: float = 1.0
    shaping: float = 0.0
    gamma: float = 0.99

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not np.isfinite(value) or (value < 0 and name != "shaping"):
                raise ValueError(f"{name}: must be a finite number >= 0, got {value!r}")
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"gamma: must be in [0, 1], got {self.gamma!r}")


def step_reward(info, weights: RewardWeights = RewardWeights(), dist_before=None, dist_after=None,
                scale: float = 1.0) -> np.ndarray:
    """r_t = w_succ 1[reach] - w_step - w_col 1[collision] - w_energy dE_t (Section 5.2),
    minus w_restricted 1[restricted entry], plus optional potential-based shaping.

    info: StepInfo. Returns (B, N) float32, zero for UAVs that did not act.
    Shaping (Ng et al. 1999, keeps optimal policies): F = shaping * (gamma * phi' - phi) with
    phi = -d / scale, d the BFS geodesic distance to the target before/after the step
    (dist_before/dist_after, (B, N)); scale normalizes d (e.g. G - 1).
    """
    acted = info.acted
    r = (weights.w_succ * info.reached
         - weights.w_step * acted
         - weights.w_col * info.collided
         - weights.w_energy * info.energy_drained
         - weights.w_restricted * info.entered_restricted)
    if weights.shaping and dist_before is not None and dist_after is not None:
        phi0 = -np.asarray(dist_before, dtype=np.float64) / scale
        phi1 = -np.asarray(dist_after, dtype=np.float64) / scale
        phi1 = np.where(info.reached, 0.0, phi1)  # terminal potential is 0
        r = r + weights.shaping * (weights.gamma * phi1 - phi0) * acted
    return (r * acted).astype(np.float32)


def potential_distance(d, grid_size: int) -> np.ndarray:
    """BFS distances as the shaping potential reads them: capped at 4 G, so an unreachable
    cell never gives an UNREACHABLE-sized potential (one rule for every trainer)."""
    return np.minimum(np.asarray(d, dtype=np.float64), 4 * grid_size)


def geodesic_distance(world) -> np.ndarray:
    """(B, N) BFS distance of each UAV's cell to its target (input of the shaping term)."""
    d = world.distance_fields()
    pos = world.positions
    b = np.arange(world.B)[:, None]
    n = np.arange(world.N)[None, :]
    return d[b, n, pos[..., 0], pos[..., 1]]

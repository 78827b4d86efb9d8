"""Eq. (14) on map regions: the task pheromone made to act across a campaign (issue 13).

The paper deposits tau_j on task T_j. In this system a task is dispatched once (and once
more after a failure or a dropout) and every episode submits new tasks at tau0, so tau_j is
read at most twice and never changes who gets what. The variant keeps the same update on a
trail per region of the map instead: the grid is cut into squares of side
DispatchParams.region_cells, a settlement of a task whose goal lies in region r applies
Eq. (14) to tau_r (evaporation rho_t, deposit kappa_s on success, kappa_f < kappa_s on a
failure, collision or dropout), and Eq. (11) reads tau_r of the task's goal region. The
orchestrator keeps the trail across a campaign's episodes, so regions where deliveries
failed stay less attractive than those where they succeeded. With pheromone "uav_region"
the trail lies on the (UAV, region) edge instead (tau_ij, the usual ACO form): it remembers
which UAV failed where, so it can act even when every task of an episode shares one region
(the paper's default scenario: the disaster region is one cell).
"""
from __future__ import annotations

import numpy as np

from .dispatch import DispatchParams, pheromone_update


class RegionTrail:
    """tau per region (x // region_cells, y // region_cells), or per (uav, region) with
    params.pheromone == "uav_region"; tau0 where nothing settled yet."""

    def __init__(self, params: DispatchParams):
        self.params = params
        self.per_uav = params.pheromone == "uav_region"
        self.tau: dict[tuple, float] = {}

    def key(self, cell, uav_id: str) -> tuple:
        s = self.params.region_cells
        r = (int(cell[0]) // s, int(cell[1]) // s)
        return (uav_id,) + r if self.per_uav else r

    def value(self, cell, uav_id: str) -> float:
        return self.tau.get(self.key(cell, uav_id), self.params.tau0)

    def matrix(self, uav_ids, cells) -> np.ndarray:
        """tau for Eq. (11): (m,) per task goal, or (N, m) per (UAV, task goal) edge."""
        if not self.per_uav:
            return np.array([self.value(c, "") for c in cells], dtype=np.float64)
        return np.array([[self.value(c, u) for c in cells] for u in uav_ids], dtype=np.float64)

    def update(self, cell, uav_id: str, success: bool) -> float:
        """Eq. (14) on the trail of `cell` (and `uav_id`); returns its new tau."""
        k = self.key(cell, uav_id)
        self.tau[k] = pheromone_update(self.tau.get(k, self.params.tau0), success, self.params)
        return self.tau[k]

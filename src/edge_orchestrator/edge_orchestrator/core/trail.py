"""Eq. (14) on map regions: the task pheromone made to act across a campaign (issue 13).

The paper deposits tau_j on task T_j. In this system a task is dispatched once (and once
more after a failure or a dropout) and every episode submits new tasks at tau0, so tau_j is
read at most twice and never changes who gets what. The variant keeps the same update on a
trail per region of the map instead: the grid is cut into squares of side
DispatchParams.region_cells, a settlement of a task whose goal lies in region r applies
Eq. (14) to tau_r (evaporation rho_t, deposit kappa_s on success, kappa_f < kappa_s on a
failure, collision or dropout), and Eq. (11) reads tau_r of the task's goal region. The
orchestrator keeps the trail across a campaign's episodes, so regions where deliveries
failed stay less attractive than those where they succeeded.
"""
from __future__ import annotations

from .dispatch import DispatchParams, pheromone_update


class RegionTrail:
    """tau per region (x // region_cells, y // region_cells); tau0 where nothing settled yet."""

    def __init__(self, params: DispatchParams):
        self.params = params
        self.tau: dict[tuple[int, int], float] = {}

    def region(self, cell) -> tuple[int, int]:
        s = self.params.region_cells
        return int(cell[0]) // s, int(cell[1]) // s

    def value(self, cell) -> float:
        return self.tau.get(self.region(cell), self.params.tau0)

    def update(self, cell, success: bool) -> float:
        """Eq. (14) on the region of `cell`; returns its new tau."""
        r = self.region(cell)
        self.tau[r] = pheromone_update(self.tau.get(r, self.params.tau0), success, self.params)
        return self.tau[r]

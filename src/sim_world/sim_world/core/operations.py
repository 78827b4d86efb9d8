"""Operations mode's world side (issue 13 item 5): the Poisson task stream and the depot.

The stream is drawn with the episode (sample_episode -> with_stream), so every process derives
it from (scenario, seed, episode): arrivals at ticks 0 .. duration - 1, a Poisson(rate) count
per tick from rng_for(seed, k, "arrivals"); the tasks themselves as an episode's are drawn
(scenario._draw_tasks) from rng_for(seed, k, "stream"), each deadline counted from its arrival
(Task.deadline is the absolute tick, as the world submits it). The world submits the tasks of
tick t just before it publishes WorldTick t (the runner the same, `arriving`).
The depot: a UAV within depot_radius of a recharge point (the depot cell, and the scenario's
recharge_points) that did not fly in a step regains recharge_rate of its battery (capped at
full) - the energy model of Section 5.1 drains a move's cost / capacity per step; the depot
gives it back at a fixed rate. `energy_rule` is the spec's Eq. (13) energy rule (issue 29);
`loss_cause` says why a UAV was lost (the one place; the runner's and the soak's counts).
"""
from __future__ import annotations

import dataclasses
from typing import Optional

import numpy as np

from uav_crowd_common.seeding import rng_for

from .config import ConfigError
from .scenario import EpisodeSpec, _draw_tasks

LOSS_CAUSES = ("energy", "energy_unreliable", "crash", "dropout")


def with_stream(spec: EpisodeSpec, goal_cells: np.ndarray) -> EpisodeSpec:
    """spec with its tasks replaced by the operations stream (extra["arrivals"]: per task its tick)."""
    cfg, seed, k = spec.config, spec.seed, spec.episode_index
    ops = cfg.operations
    counts = rng_for(seed, k, "arrivals").poisson(ops.rate, ops.duration)
    arrivals = np.repeat(np.arange(ops.duration), counts).tolist()
    drawn = _draw_tasks(cfg, rng_for(seed, k, "stream"), goal_cells,
                        max(u.payload_capacity for u in spec.uavs), n=len(arrivals))
    tasks = tuple(dataclasses.replace(t, deadline=a + t.deadline) for t, a in zip(drawn, arrivals))
    spec = dataclasses.replace(spec, tasks=tasks, extra={**spec.extra, "arrivals": tuple(arrivals)})
    away = energy_rule(spec).unreachable_points(spec.depot)
    if away:
        raise ConfigError("operations.recharge_points", f"{[list(p) for p in away]} cannot be "
                                                        f"reached from the depot {list(spec.depot)}")
    return spec


def recharge_points(spec: EpisodeSpec) -> tuple:
    """The cells where the spec's UAVs recharge: the depot first, then the scenario's points."""
    ops = spec.config.operations
    return ((int(spec.depot[0]), int(spec.depot[1])),) + tuple((int(x), int(y)) for x, y in ops.recharge_points)


def energy_rule(spec: EpisodeSpec):
    """The spec's Eq. (13) energy rule in operations mode (edge_orchestrator.core.energy), else
    None: the map's blocked cells, its recharge points and the scenario's reserve."""
    if spec.config.operations is None:
        return None
    from edge_orchestrator.core.energy import EnergyRule

    return EnergyRule(spec.grid.blocked(), recharge_points(spec), spec.config.operations.reserve,
                      spec.config.action_set)


def loss_cause(view, unreliable: bool) -> Optional[str]:
    """Why the step that ended at a UAV's WorldTick entry `view` lost it (None: not lost):
    its battery ran dry ("energy_unreliable" for an unreliable UAV, whose noise may have
    flown it off its way), a terminal collision, or its dropout tick."""
    if view.out_of_energy:
        return "energy_unreliable" if unreliable else "energy"
    if view.crashed:
        return "crash"
    return "dropout" if view.dropped else None


def arrival_of(spec: EpisodeSpec) -> list[int]:
    """Per task the tick it arrives (0 for every task of an episode outside operations mode)."""
    return list(spec.extra.get("arrivals", (0,) * len(spec.tasks)))


def arriving(spec: EpisodeSpec, tick: int) -> list:
    """The spec's tasks that arrive at `tick`, in task order (the world submits them so)."""
    return [t for t, a in zip(spec.tasks, arrival_of(spec)) if a == int(tick)]


@dataclasses.dataclass(frozen=True)
class Depot:
    """Where the UAVs of an operations run recharge: the recharge points (the depot cell
    first), radius (cells), rate per tick."""

    points: tuple
    radius: float
    rate: float

    @classmethod
    def of(cls, spec: EpisodeSpec) -> Optional["Depot"]:
        """The spec's depot in operations mode, else None."""
        ops = spec.config.operations
        if ops is None:
            return None
        return cls(recharge_points(spec), float(ops.depot_radius), float(ops.recharge_rate))

    @property
    def cell(self) -> tuple:
        return self.points[0]

    def home(self, cell) -> bool:
        """Is a UAV at `cell` at a recharge point (within radius, Euclidean)?"""
        return any((cell[0] - x) ** 2 + (cell[1] - y) ** 2 <= self.radius**2 + 1e-9 for x, y in self.points)

    def recharge(self, world, b: int, n: int, acted: np.ndarray) -> None:
        """After a step of row b: each alive UAV at a recharge point that did not fly regains `rate`."""
        cells = np.array(world.cells_of(b)[:n]).reshape(-1, 1, 2)
        d2 = ((cells - np.array(self.points)[None]) ** 2).sum(axis=2).min(axis=1)
        at = (d2 <= self.radius**2 + 1e-9) & world.alive[b, :n] & ~acted[b, :n]
        world.energy[b, :n] = np.where(at, np.minimum(world.energy[b, :n] + self.rate, 1.0),
                                       world.energy[b, :n])

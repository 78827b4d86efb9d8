"""Operations mode's world side (issue 13 item 5): the Poisson task stream and the depot.

The stream is drawn with the episode (sample_episode -> with_stream), so every process derives
it from (scenario, seed, episode): arrivals at ticks 0 .. duration - 1, a Poisson(rate) count
per tick from rng_for(seed, k, "arrivals"); the tasks themselves as an episode's are drawn
(scenario._draw_tasks) from rng_for(seed, k, "stream"), each deadline counted from its arrival
(Task.deadline is the absolute tick, as the world submits it). The world submits the tasks of
tick t just before it publishes WorldTick t (the runner the same, `arriving`).
The depot: a UAV within depot_radius of the depot cell that did not fly in a step regains
recharge_rate of its battery (capped at full) - the energy model of Section 5.1 drains a move's
cost / capacity per step; the depot gives it back at a fixed rate.
"""
from __future__ import annotations

import dataclasses
from typing import Optional

import numpy as np

from uav_crowd_common.seeding import rng_for

from .scenario import EpisodeSpec, _draw_tasks


def with_stream(spec: EpisodeSpec, goal_cells: np.ndarray) -> EpisodeSpec:
    """spec with its tasks replaced by the operations stream (extra["arrivals"]: per task its tick)."""
    cfg, seed, k = spec.config, spec.seed, spec.episode_index
    ops = cfg.operations
    counts = rng_for(seed, k, "arrivals").poisson(ops.rate, ops.duration)
    arrivals = np.repeat(np.arange(ops.duration), counts).tolist()
    drawn = _draw_tasks(cfg, rng_for(seed, k, "stream"), goal_cells,
                        max(u.payload_capacity for u in spec.uavs), n=len(arrivals))
    tasks = tuple(dataclasses.replace(t, deadline=a + t.deadline) for t, a in zip(drawn, arrivals))
    return dataclasses.replace(spec, tasks=tasks, extra={**spec.extra, "arrivals": tuple(arrivals)})


def arrival_of(spec: EpisodeSpec) -> list[int]:
    """Per task the tick it arrives (0 for every task of an episode outside operations mode)."""
    return list(spec.extra.get("arrivals", (0,) * len(spec.tasks)))


def arriving(spec: EpisodeSpec, tick: int) -> list:
    """The spec's tasks that arrive at `tick`, in task order (the world submits them so)."""
    return [t for t, a in zip(spec.tasks, arrival_of(spec)) if a == int(tick)]


@dataclasses.dataclass(frozen=True)
class Depot:
    """Where the UAVs of an operations run recharge: cell, radius (cells), rate per tick."""

    cell: tuple
    radius: float
    rate: float

    @classmethod
    def of(cls, spec: EpisodeSpec) -> Optional["Depot"]:
        """The spec's depot in operations mode, else None."""
        ops = spec.config.operations
        if ops is None:
            return None
        return cls((int(spec.depot[0]), int(spec.depot[1])), float(ops.depot_radius),
                   float(ops.recharge_rate))

    def home(self, cell) -> bool:
        """Is a UAV at `cell` at the depot (within radius, Euclidean)?"""
        dx, dy = cell[0] - self.cell[0], cell[1] - self.cell[1]
        return dx * dx + dy * dy <= self.radius**2 + 1e-9

    def recharge(self, world, b: int, n: int, acted: np.ndarray) -> None:
        """After a step of row b: each alive UAV at the depot that did not fly regains `rate`."""
        cells = np.array(world.cells_of(b)[:n]).reshape(-1, 2)
        d2 = ((cells - np.array(self.cell)) ** 2).sum(axis=1)
        at = (d2 <= self.radius**2 + 1e-9) & world.alive[b, :n] & ~acted[b, :n]
        world.energy[b, :n] = np.where(at, np.minimum(world.energy[b, :n] + self.rate, 1.0),
                                       world.energy[b, :n])

"""The world's side of one lockstep episode (docs/lockstep.md) on a BatchWorld with B = 1.

The world node wraps this; it publishes `views()` each tick and hands `step()` the UAVs'
answers. Activation and targets follow the answers exactly as the in-process runner's
assign / outcome / withdraw calls set them.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from .batch import BatchWorld, StepInfo
from .scenario import EpisodeSpec


@dataclass(frozen=True)
class Intent:
    """One UAV's answer to a tick."""

    action: int
    flying: bool
    new_target: bool = False
    target: tuple[int, int] = (0, 0)
    target_radius: float = 0.0


@dataclass(frozen=True)
class UavView:
    """What the world publishes of one UAV at a tick (the flags are of the step that ended)."""

    cell: tuple[int, int]
    energy: float
    in_contact: bool
    alive: bool
    active: bool
    reached: bool = False
    delivery_failed: bool = False
    collided: bool = False
    crashed: bool = False
    out_of_energy: bool = False
    dropped: bool = False


_FLAGS = ("reached", "delivery_failed", "collided", "crashed", "out_of_energy", "dropped")


class WorldStepper:
    def __init__(self, spec: EpisodeSpec):
        self.spec = spec
        self.world = BatchWorld([spec])
        self.world.set_enabled(np.zeros((1, spec.n_uavs), dtype=bool))
        self.tick = 0
        self.last: Optional[StepInfo] = None
        self.comm_losses = 0  # answers that did not come before the tick deadline
        self.misses = [0] * spec.n_uavs  # ticks in a row each UAV in contact did not answer

    @property
    def n_uavs(self) -> int:
        return self.spec.n_uavs

    @property
    def t_max(self) -> int:
        return int(self.spec.config.t_max)

    def in_contact(self, i: int) -> bool:
        return self.tick < int(self.spec.dropout_tick[i])

    def expected(self) -> list[int]:
        """UAVs whose answer this tick waits for."""
        return [i for i in range(self.n_uavs) if self.in_contact(i)]

    def awaited(self, give_up_after: int = 0) -> list[int]:
        """UAVs in contact still waited for: those that missed fewer than `give_up_after`
        ticks in a row (0: all of them). A crashed agent then costs no tick deadline; it is
        waited for again once it answers."""
        return [i for i in self.expected() if give_up_after <= 0 or self.misses[i] < give_up_after]

    def views(self) -> list[UavView]:
        w = self.world
        pos, energy = w.positions[0], w.energy[0]
        flags = {f: (getattr(self.last, f)[0] if self.last is not None
                     else np.zeros(self.n_uavs, dtype=bool)) for f in _FLAGS}
        ended = flags["reached"] | flags["crashed"] | flags["out_of_energy"]
        present = w.alive[0] & w.enabled[0] & ~w.arrived[0] & ~ended
        return [UavView((int(pos[i, 0]), int(pos[i, 1])), float(energy[i]), self.in_contact(i),
                        bool(w.alive[0, i]), bool(present[i]),
                        **{f: bool(flags[f][i]) for f in _FLAGS}) for i in range(self.n_uavs)]

    def totals(self) -> tuple[int, int]:
        """(UAV-steps flown, collision events) so far."""
        return int(self.world.steps[0].sum()), int(self.world.collisions[0].sum())

    def step(self, intents: dict[int, Intent]) -> StepInfo:
        """Apply the answers of this tick and advance the world one step. A UAV in contact
        without an answer holds still (it is grounded for this step) and is counted."""
        w = self.world
        actions = np.zeros((1, self.n_uavs), dtype=np.int64)
        for i in range(self.n_uavs):
            intent = intents.get(i)
            self.misses[i] = int(intent is None and self.in_contact(i)) * (self.misses[i] + 1)
            if intent is None:
                if self.in_contact(i):
                    self.comm_losses += 1
                if w.enabled[0, i]:
                    w.deactivate([0], [i])
                continue
            if intent.new_target:
                w.set_targets(np.array([intent.target]), intent.target_radius,
                              env_ids=[0], uav_ids=[i])
            if intent.flying != bool(w.enabled[0, i]):
                (w.activate if intent.flying else w.deactivate)([0], [i])
            actions[0, i] = int(intent.action)
        self.last = w.step(actions)
        self.tick += 1
        return self.last

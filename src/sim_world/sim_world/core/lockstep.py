"""The world's side of one lockstep episode (docs/lockstep.md, per tick steps 1 and 5).

A WorldStepper plays one episode on one row of a BatchWorld: its own B = 1 world (the world
node: `views()` each tick, `step()` with the UAVs' answers) or row b of a world shared by a
batch of episodes (the in-process runner: `apply()` each episode's answers, one batched
`BatchWorld.step`, then `advanced()`). Either way activation and targets follow the answers.
"""
from __future__ import annotations

from typing import NamedTuple, Optional

import numpy as np

from uav_crowd_common.names import task_name

from .batch import BatchWorld, StepInfo
from .operations import Depot
from .scenario import EpisodeSpec


class Intent(NamedTuple):   # NamedTuples: built per UAV per tick, a frozen dataclass costs more
    """One UAV's answer to a tick."""

    action: int
    flying: bool
    new_target: bool = False
    target: tuple[int, int] = (0, 0)
    target_radius: float = 0.0
    used_planner: bool = False   # informational: the world does not read it


class UavView(NamedTuple):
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


def submission(task) -> dict:
    """A scenario Task as the world submits it to the orchestrator (SubmitTask's fields)."""
    return dict(task_id=task_name(task.task_id), goal=(int(task.goal[0]), int(task.goal[1])),
                urgency=float(task.urgency), payload_req=float(task.payload),
                deadline_tick=int(task.deadline), value=float(task.value), region_radius=0.0)


_FLAGS = ("reached", "delivery_failed", "collided", "crashed", "out_of_energy", "dropped")


class WorldStepper:
    """spec's episode on row `row` of `world` (default: a world of its own, B = 1)."""

    def __init__(self, spec: EpisodeSpec, world: Optional[BatchWorld] = None, row: int = 0):
        self.spec = spec
        self.world = world if world is not None else BatchWorld([spec])
        self.b = int(row) if world is not None else 0
        n = spec.n_uavs
        self.world.deactivate([self.b] * n, list(range(n)))
        self.tick = 0
        self.last: Optional[StepInfo] = None
        self.comm_losses = 0  # answers that did not come before the tick deadline
        self.misses = [0] * spec.n_uavs  # ticks in a row each UAV in contact did not answer
        self.depot = Depot.of(spec)      # operations mode: UAVs recharge there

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
        """What the world publishes of each UAV at this tick (WorldTick)."""
        w, b, n = self.world, self.b, self.n_uavs
        last = self.last
        flags = (np.stack([getattr(last, f)[b, :n] for f in _FLAGS]) if last is not None
                 else np.zeros((len(_FLAGS), n), dtype=bool))
        reached, _, _, crashed, out_of_energy, _ = flags
        alive = w.alive[b, :n]
        present = alive & w.enabled[b, :n] & ~w.arrived[b, :n] & ~(reached | crashed | out_of_energy)
        contact = self.tick < self.spec.dropout_tick
        # one tolist() per array: Python scalars for every field at once
        rows = zip(w.cells_of(b)[:n], w.energy[b, :n].tolist(), contact.tolist(),
                   alive.tolist(), present.tolist(), *flags.tolist())
        return [UavView(*row) for row in rows]

    def totals(self) -> tuple[int, int]:
        """(UAV-steps flown, collision events) so far."""
        return int(self.world.steps[self.b].sum()), int(self.world.collisions[self.b].sum())

    def apply(self, intents: dict[int, Intent]) -> np.ndarray:
        """Targets and activation from this tick's answers; returns the row's actions. A UAV
        in contact without an answer holds still (it is grounded for this step) and is counted."""
        w, b = self.world, self.b
        actions = np.zeros(w.N, dtype=np.int64)
        for i in range(self.n_uavs):
            intent = intents.get(i)
            self.misses[i] = int(intent is None and self.in_contact(i)) * (self.misses[i] + 1)
            if intent is None:
                if self.in_contact(i):
                    self.comm_losses += 1
                if w.enabled[b, i]:
                    w.deactivate([b], [i])
                continue
            if intent.new_target:
                w.set_targets(np.array([intent.target]), intent.target_radius,
                              env_ids=[b], uav_ids=[i])
            if intent.flying != bool(w.enabled[b, i]):
                (w.activate if intent.flying else w.deactivate)([b], [i])
            actions[i] = int(intent.action)
        return actions

    def advanced(self, info: StepInfo) -> None:
        """The (possibly batched) world step that applied this row's actions happened."""
        self.last = info
        self.tick += 1
        if self.depot is not None:
            self.depot.recharge(self.world, self.b, self.n_uavs, info.acted)

    def step(self, intents: dict[int, Intent]) -> StepInfo:
        """apply() and advance this stepper's own world (B = 1) one step."""
        if self.world.B != 1:
            raise ValueError(f"step: the world is shared by {self.world.B} episodes; apply() each, "
                             "step the world once, then advanced()")
        info = self.world.step(self.apply(intents)[None])
        self.advanced(info)
        return info

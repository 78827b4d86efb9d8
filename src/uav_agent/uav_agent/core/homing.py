"""Operations mode's agent side (issue 13 item 5): a UAV that holds no task flies home.

Home is the depot (sim_world.core.operations.Depot): the policy steers to the depot cell, the
world is told once per trip that the UAV's target is the depot (reached within its radius);
there the UAV stops, so the world recharges it, and it stays available for dispatch.
"""
from __future__ import annotations

from typing import Optional

from sim_world.core.lockstep import Intent
from sim_world.core.operations import Depot


class Homing:
    """The way home of one UAV of an operations run."""

    def __init__(self, depot: Depot):
        self.depot = depot
        self.told = False   # the world knows the depot is this UAV's target

    def away(self) -> None:
        """The UAV took a task: the world's target is the task's until the UAV flies home again."""
        self.told = False

    def steer(self, me) -> Optional[tuple]:
        """The depot cell while the UAV (its WorldTick entry `me`) is alive and not home, else None."""
        if not me.alive or self.depot.home(me.cell):
            return None
        return self.depot.cell

    def intent(self, action: int, flying: bool) -> Intent:
        """The answer of a UAV without a task: fly home (flying) or stay put."""
        if not flying:
            return Intent(0, False)
        new, self.told = not self.told, True
        return Intent(int(action), True, new, self.depot.cell, self.depot.radius)

"""Operations mode's agent side (issue 13 item 5, issue 29): a UAV without a task flies home.

Home is the recharge point least costly to reach (sim_world.core.operations.Depot's points,
the depot first; the energy rule's least-cost fields): the policy steers to it, the world is
told once per trip that the UAV's target is that point (reached within the depot radius);
there the UAV stops, so the world recharges it, and it stays available for dispatch.
"""
from __future__ import annotations

from typing import Optional

from sim_world.core.lockstep import Intent
from sim_world.core.operations import Depot


class Homing:
    """The way home of one UAV of an operations run (rule: its EnergyRule, for the nearest point)."""

    def __init__(self, depot: Depot, rule=None):
        self.depot, self.rule = depot, rule
        self.told = False    # the world knows this trip's point is this UAV's target
        self.point = None    # the recharge point of this trip

    def away(self) -> None:
        """The UAV took a task: the world's target is the task's until the UAV flies home again."""
        self.told, self.point = False, None

    def steer(self, me) -> Optional[tuple]:
        """The trip's recharge point while the UAV (its WorldTick entry `me`) is alive and not
        home, else None."""
        if not me.alive or self.depot.home(me.cell):
            return None
        if self.point is None:
            self.point = self.depot.cell if self.rule is None else self.rule.nearest_point(me.cell)
        return self.point

    def intent(self, action: int, flying: bool) -> Intent:
        """The answer of a UAV without a task: fly home (flying) or stay put."""
        if not flying:
            return Intent(0, False)
        new, self.told = not self.told, True
        return Intent(int(action), True, new, self.point, self.depot.radius)

"""Operations mode's agent side (issue 13 item 5, issue 29): a UAV without a task flies home.

Home is the recharge point least costly to reach (sim_world.core.operations.Depot's points,
the depot first; the energy rule's least-cost fields). The policy steers to the cell
`lookahead` moves along a least-cost path home (EnergyRule.way_home), as it steers to a
planner route's waypoint on a task: the window policy alone wanders in a cul-de-sac, and a
UAV that wanders on its way home runs dry (issue 29: an unreliable UAV's noise on top did,
in the soak). The world is told once per trip that the UAV's target is the point (reached
within the depot radius); there the UAV stops, so the world recharges it, and it stays
available for dispatch.
"""
from __future__ import annotations

from typing import Optional

from sim_world.core.lockstep import Intent
from sim_world.core.operations import Depot


class Homing:
    """The way home of one UAV of an operations run (rule: its EnergyRule, for the nearest
    point and the path; without one the UAV steers straight at the depot)."""

    def __init__(self, depot: Depot, rule=None, lookahead: int = 2):
        if lookahead < 1:
            raise ValueError(f"lookahead: must be >= 1, got {lookahead!r}")
        self.depot, self.rule, self.lookahead = depot, rule, int(lookahead)
        self.told = False    # the world knows this trip's point is this UAV's target
        self.point = None    # the recharge point of this trip

    def away(self) -> None:
        """The UAV took a task: the world's target is the task's until the UAV flies home again."""
        self.told, self.point = False, None

    def steer(self, me) -> Optional[tuple]:
        """The local goal on the way to the trip's recharge point while the UAV (its WorldTick
        entry `me`) is alive and not home, else None."""
        if not me.alive or self.depot.home(me.cell):
            return None
        if self.point is None:
            self.point = self.depot.cell if self.rule is None else self.rule.nearest_point(me.cell)
        if self.rule is None:
            return self.point
        return self.rule.way_home(me.cell, self.point, self.lookahead)

    def intent(self, action: int, flying: bool) -> Intent:
        """The answer of a UAV without a task: fly home (flying) or stay put."""
        if not flying:
            return Intent(0, False)
        new, self.told = not self.told, True
        return Intent(int(action), True, new, self.point, self.depot.radius)

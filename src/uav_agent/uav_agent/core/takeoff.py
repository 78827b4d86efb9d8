"""Take-off from a shared depot: a slot per UAV and a clear sky around it. No rclpy.

All N UAVs of an episode start on the cells nearest one depot and, with one disaster region,
fly the same way: leaving together they merge onto one route and share cells (issue 12:
81% of the UAV-UAV conflicts fell in the first 10 moves). A UAV stays on the ground (not in
the air: it neither acts nor counts in a conflict) until
  its slot     tick >= index * gap (the UAVs leave in index order, `gap` ticks apart), and
  clear sky    no UAV in the air within `clearance` cells (Chebyshev) of its cell, read from
               what its local window shows (the other-UAVs-in-the-air channel).
Once in the air it stays in the air. One rule for every driver: AgentEpisode (the runner and
the agent node) and the evaluator (uav_agent.core.evaluation.run_episodes).
Defaults gap 2, clearance 1, checked on tuning maps (docs/results/nav_sweep.txt): Success 0.981
there, and every other value within noise of the best (gap 0 below it, paired p = 0.013); the
sweep's tie-break on conflicts would take gap 3 / clearance 2 (0.019 / 0.024 conflicts per
UAV-step against 0.042), kept for issue 25, where conflicts become holds or losses.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable


@dataclass(frozen=True)
class TakeoffRule:
    """gap: ticks between two UAVs' slots (0: every UAV may leave at tick 0); clearance:
    cells around a UAV that must be free of UAVs in the air (0: no check)."""

    gap: int = 2
    clearance: int = 1

    def __post_init__(self):
        for name in ("gap", "clearance"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 0:
                raise ValueError(f"takeoff_{name}: must be an int >= 0, got {v!r}")

    def slot(self, index: int) -> int:
        """The first tick UAV `index` may take off."""
        return int(index) * self.gap

    def cleared(self, index: int, tick: int, cell, others: Iterable) -> bool:
        """May UAV `index`, on the ground at `cell`, take off at `tick`? others: the cells of
        the other UAVs in the air."""
        if tick < self.slot(index):
            return False
        x, y, r = int(cell[0]), int(cell[1]), self.clearance
        return r == 0 or all(max(abs(int(o[0]) - x), abs(int(o[1]) - y)) > r for o in others)


ALL_AT_ONCE = TakeoffRule(0, 0)   # every UAV leaves at tick 0 (the behaviour before the rule)

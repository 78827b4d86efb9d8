"""The UAVs in the air at one tick, by cell: each agent's neighbours without walking the fleet.

Each agent needs the other UAVs in the air only near it: inside its observation window (the
`local` mode's radius R, the oracle's 8 neighbours) and inside the take-off clearance. Built
from the whole WorldTick once per message and tick (a container's agents share it:
uav_agent.conversions.air_index), it answers `near(me, reach)` by looking up the (2 reach + 1)^2
cells around `me`, so an agent's share of a tick no longer grows with the fleet (issue 28).
No rclpy.
"""
from __future__ import annotations

import collections
from typing import Iterable, Sequence

from uav_agent.core.agent_core import in_air


class AirIndex:
    """cells: (x, y) per UAV; active, alive: the WorldTick flags; withdrawn, assigned: the
    indices of the tick's withdrawals and new assignments (agent_core.in_air)."""

    def __init__(self, cells: Sequence, active: Sequence[bool], alive: Sequence[bool],
                 withdrawn: Iterable[int] = (), assigned: Iterable[int] = ()):
        self.cells = [(int(c[0]), int(c[1])) for c in cells]
        self.air = in_air(active, alive, withdrawn, assigned)
        self.at: dict = collections.defaultdict(list)   # cell -> the UAVs in the air there
        for j, up in enumerate(self.air):
            if up:
                self.at[self.cells[j]].append(j)

    def near(self, me: int, reach: int) -> list:
        """The cells of the UAVs other than `me` in the air within Chebyshev distance `reach`
        of me's cell (one entry per UAV; order: by cell, row-major around me)."""
        x, y = self.cells[me]
        r = int(reach)
        out = []
        for i in range(x - r, x + r + 1):
            for j in range(y - r, y + r + 1):
                out.extend((i, j) for k in self.at.get((i, j), ()) if k != me)
        return out

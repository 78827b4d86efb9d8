"""One UAV's mission bookkeeping: the task it flies, its route, its local goal, its outcome.

The in-process runner and the agent node both drive a UavMission per UAV, so the two agree
on when a task ends and how (docs/lockstep.md). No rclpy here.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

Cell = tuple[int, int]
# lookahead L per observation mode: 3 cells ahead is often across a wall for a policy that
# sees only its window. Chosen on tuning maps (`python benchmarks/policy_quality.py --sweep`,
# docs/results/nav_sweep.txt, seed 1000010, random + maze): L = 1 0.891, 2 0.981, 3 0.941,
# 4 0.903 (2 beats each, paired p = 0.0005); bfs_oracle policies read the BFS progress to any
# waypoint and keep 3
LOOKAHEAD = {"bfs_oracle": 3, "local": 2}
# after this many ticks without reaching a further route cell the local goal is the route's
# next cell (L = 1) until the UAV gains ground: a UAV stuck in a dead end beside its route
# that it cannot see out of (its own trace, no map oracle). The same sweep: m = 0 0.945
# (p = 0.0005 against m = 10's 0.981), m = 5 0.975, m = 20 0.978 (both within noise of 10)
STALL = 10


@dataclass(frozen=True)
class Outcome:
    """How a task ended: kind is delivered | delivery_failed | crashed | out_of_energy."""

    task_id: str
    kind: str
    success: bool
    collision: bool


@dataclass
class StepFlags:
    """What the world says of one UAV for the step that just ended."""

    reached: bool = False
    delivery_failed: bool = False
    collided: bool = False
    crashed: bool = False
    out_of_energy: bool = False


class UavMission:
    """The task a UAV holds and how it flies it (guidance a myopic policy can follow).

    lookahead L: the local goal is the route cell L cells past the furthest route cell
    reached (the planner's next waypoint); without a route it is the task goal.
    off_route k: a planned route is planned again (replan_reason) when the UAV is more than
    k cells (Chebyshev) from the rest of it, or a cell of it up to the local goal is blocked,
    or it was planned for another map version; a route of an old map version is never
    followed (the local goal is then the task goal until the new route comes).
    stall m: after m local_goal calls (ticks) in a row without a further route cell reached,
    the local goal is the next route cell until one is (None: never).
    """

    def __init__(self, lookahead: int = 3, off_route: int = 2, stall: Optional[int] = STALL):
        if lookahead < 1:
            raise ValueError(f"lookahead: must be >= 1, got {lookahead!r}")
        if off_route < 1:
            raise ValueError(f"off_route: must be >= 1, got {off_route!r}")
        if stall is not None and stall < 1:
            raise ValueError(f"stall: must be >= 1 or None, got {stall!r}")
        self.lookahead, self.off_route, self.stall = lookahead, off_route, stall
        self.stalled = 0        # ticks since a further route cell was reached
        self.task_id: Optional[str] = None
        self.goal: Optional[Cell] = None
        self.route: Optional[list[Cell]] = None
        self.planned = False    # the route is a planner's (not the task goal alone)
        self.route_version = 0  # the map version it was planned on
        self.map_version = 0    # the map version flown now
        self.progress = 0
        self.hit = False        # a collision event on the current task
        self.grounded = False   # crashed or out of energy: never available again

    @property
    def flying(self) -> bool:
        return self.task_id is not None

    def assign(self, task_id: str, goal: Cell, route: Optional[list[Cell]] = None,
               map_version: Optional[int] = None) -> None:
        self.task_id, self.goal = task_id, (int(goal[0]), int(goal[1]))
        self.hit = False
        self.set_route(route, map_version, planned=bool(route))

    def set_route(self, route: Optional[list[Cell]], map_version: Optional[int] = None,
                  planned: bool = True) -> None:
        """A (new) route for the task held, planned on map_version (default: the current).
        planned: flown on a planner's route (route None: one is wanted: replan_reason says so)."""
        self.route = [tuple(map(int, c)) for c in route] if route else None
        self.planned = bool(planned)
        self.route_version = self.map_version if map_version is None else int(map_version)
        self.progress = self.stalled = 0

    def withdraw(self) -> Optional[str]:
        """The orchestrator took the task back; returns its id."""
        task, self.task_id, self.goal, self.route, self.planned = self.task_id, None, None, None, False
        return task

    def _stale(self) -> bool:
        return self.route is not None and self.route_version != self.map_version

    def replan_reason(self, cell: Cell, blocked) -> Optional[str]:
        """Why the planned route must be planned again from `cell`, or None. blocked: (G, G)
        bool of the current map (obstacles, hard zones)."""
        if not self.planned or self.task_id is None:
            return None
        if self.route is None:
            return f"no route for map version {self.map_version}"
        if self._stale():
            return f"the route is for map version {self.route_version}, the map is version {self.map_version}"
        x, y = int(cell[0]), int(cell[1])
        ahead = self.route[self.progress:]
        off = min(max(abs(cx - x), abs(cy - y)) for cx, cy in ahead)
        if off > self.off_route:
            return f"{off} cells off the route (more than {self.off_route})"
        for c in ahead[1:self.lookahead + 1]:
            if blocked[c[0], c[1]]:
                return f"waypoint {c} is blocked"
        return None

    def local_goal(self, cell: Cell) -> Optional[Cell]:
        """The cell the policy steers to: the route cell `lookahead` past the furthest
        route cell reached (1 past it once stalled), or the task goal (no route, or one of an
        old map version). Called once per tick."""
        if self.route is None or self._stale():
            return self.goal
        here = (int(cell[0]), int(cell[1]))
        self.stalled += 1
        for j in range(len(self.route) - 1, self.progress, -1):
            if self.route[j] == here:
                self.progress, self.stalled = j, 0
                break
        ahead = 1 if self.stall is not None and self.stalled >= self.stall else self.lookahead
        return self.route[min(self.progress + ahead, len(self.route) - 1)]

    def after_step(self, flags: StepFlags) -> Optional[Outcome]:
        """Book one world step; returns the task's outcome when the step ended it."""
        if self.task_id is None:
            return None
        self.hit |= bool(flags.collided)
        if flags.reached:
            ok = not flags.delivery_failed
            outcome = Outcome(self.task_id, "delivered" if ok else "delivery_failed", ok, self.hit)
        elif flags.crashed or flags.out_of_energy:
            self.grounded = True
            outcome = Outcome(self.task_id, "crashed" if flags.crashed else "out_of_energy",
                              False, self.hit or bool(flags.crashed))
        else:
            return None
        self.withdraw()
        return outcome

"""One UAV's mission bookkeeping: the task it flies, its route, its local goal, its outcome.

The in-process runner and the agent node both drive a UavMission per UAV, so the two agree
on when a task ends and how (docs/lockstep.md). No rclpy here.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

Cell = tuple[int, int]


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
    """The task a UAV holds and how it flies it.

    lookahead: the local goal is the route cell this many cells past the furthest route cell
    reached (the planner's next waypoint); without a route it is the task goal.
    """

    def __init__(self, lookahead: int = 3):
        if lookahead < 1:
            raise ValueError(f"lookahead: must be >= 1, got {lookahead!r}")
        self.lookahead = lookahead
        self.task_id: Optional[str] = None
        self.goal: Optional[Cell] = None
        self.route: Optional[list[Cell]] = None
        self.progress = 0
        self.hit = False        # a collision event on the current task
        self.grounded = False   # crashed or out of energy: never available again

    @property
    def flying(self) -> bool:
        return self.task_id is not None

    def assign(self, task_id: str, goal: Cell, route: Optional[list[Cell]] = None) -> None:
        self.task_id, self.goal = task_id, (int(goal[0]), int(goal[1]))
        self.route = [tuple(map(int, c)) for c in route] if route else None
        self.progress, self.hit = 0, False

    def withdraw(self) -> Optional[str]:
        """The orchestrator took the task back; returns its id."""
        task, self.task_id, self.goal, self.route = self.task_id, None, None, None
        return task

    def local_goal(self, cell: Cell) -> Optional[Cell]:
        """The cell the policy steers to: the route cell `lookahead` past the furthest
        route cell reached, or the task goal."""
        if self.route is None:
            return self.goal
        here = (int(cell[0]), int(cell[1]))
        for j in range(len(self.route) - 1, self.progress, -1):
            if self.route[j] == here:
                self.progress = j
                break
        return self.route[min(self.progress + self.lookahead, len(self.route) - 1)]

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

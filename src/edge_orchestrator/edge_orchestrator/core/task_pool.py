"""Task pool: delivery tasks, their states and a per-task history.

States and legal transitions (anything else is refused as an illegal transition):
    queued      -> assigned | expired
    assigned    -> in_progress | completed | failed | reassigned | expired
    in_progress -> completed | failed | reassigned | expired
    reassigned  -> assigned | failed | expired   (waits for its one re-dispatch)
    completed, failed, expired: terminal
A task is re-dispatched at most `max_reassignments` times (default once); the UAVs that
dropped it are remembered in `excluded` and never get it again.
The pool keeps its unfinished tasks apart (`live`) and the last RECENT tasks to finish
(`recent`), so a tick's work and the task pool message (`view`) do not grow with the run
(issue 29). With keep_finished off (operations mode) a task that leaves `recent` leaves
`tasks` too, as a `Done` record of what the run's metrics need (`all`).
"""
from __future__ import annotations

import collections
from dataclasses import dataclass, field
from enum import Enum
from typing import NamedTuple, Optional

from .validation import (DUPLICATE_ID, ILLEGAL_TRANSITION, UNKNOWN_TASK, CAPACITY, Rejected,
                         check_bool, check_cell, check_id, check_int, check_real, check_time)


class TaskState(str, Enum):
    QUEUED = "queued"
    ASSIGNED = "assigned"
    IN_PROGRESS = "in_progress"
    COMPLETED = "completed"
    FAILED = "failed"
    REASSIGNED = "reassigned"
    EXPIRED = "expired"


S = TaskState
TRANSITIONS: dict[TaskState, frozenset] = {
    S.QUEUED: frozenset({S.ASSIGNED, S.EXPIRED}),
    S.ASSIGNED: frozenset({S.IN_PROGRESS, S.COMPLETED, S.FAILED, S.REASSIGNED, S.EXPIRED}),
    S.IN_PROGRESS: frozenset({S.COMPLETED, S.FAILED, S.REASSIGNED, S.EXPIRED}),
    S.REASSIGNED: frozenset({S.ASSIGNED, S.FAILED, S.EXPIRED}),
    S.COMPLETED: frozenset(), S.FAILED: frozenset(), S.EXPIRED: frozenset(),
}
OPEN_STATES = frozenset({S.QUEUED, S.REASSIGNED})          # waiting for a UAV
ACTIVE_STATES = frozenset({S.ASSIGNED, S.IN_PROGRESS})     # a UAV holds it
TERMINAL_STATES = frozenset({S.COMPLETED, S.FAILED, S.EXPIRED})
RECENT = 64   # finished tasks the task pool message carries besides the unfinished ones


@dataclass(frozen=True)
class HistoryEntry:
    time: float
    state: TaskState
    uav: Optional[str]
    reason: str


@dataclass
class Task:
    """goal cell; urgency u_j in (0, 1]; payload_req (kg); deadline_steps after created_at;
    value (V_task credit when delivered); zone_safe: goal outside restricted zones."""
    task_id: str
    goal: tuple[int, int]
    urgency: float
    payload_req: float
    deadline_steps: int
    value: float
    created_at: float
    zone_safe: bool = True
    state: TaskState = S.QUEUED
    uav: Optional[str] = None
    pheromone: float = 1.0
    reassign_count: int = 0
    excluded: set = field(default_factory=set)
    history: list = field(default_factory=list)
    delivered_at: Optional[float] = None
    region_radius: float = 0.0   # reached within this many cells of goal (echoed to the UAV)

    @property
    def due_at(self) -> float:
        return self.created_at + self.deadline_steps


class Done(NamedTuple):
    """A finished task the pool let go: what the metrics of the run read of it."""

    task_id: str
    state: TaskState
    created_at: float
    due_at: float
    delivered_at: Optional[float]
    value: float
    busy: float   # UAV-ticks it was held (ops_metrics.busy_ticks)


class TaskPool:
    def __init__(self, grid_size: int, tau0: float = 1.0, max_tasks: int = 10000):
        """max_tasks: the unfinished tasks it holds at most (and every task, keep_finished on)."""
        self.grid_size = grid_size
        self.tau0 = tau0
        self.max_tasks = max_tasks
        self.keep_finished = True
        self.tasks: dict[str, Task] = {}
        self.done: list[Done] = []   # keep_finished off: the finished tasks let go, in order
        self.live: dict[str, Task] = {}   # not terminal, by id
        self.recent: collections.deque = collections.deque()   # the last RECENT finished, oldest first
        self._gone: set = set()   # ids of the Done tasks

    def submit(self, task_id: str, goal, urgency: float, payload_req: float, deadline_steps: int,
               value: float, now: float, zone_safe: bool = True,
               region_radius: float = 0.0) -> Task:
        """Validate every field, then queue the task (pheromone starts at tau0)."""
        check_id("task_id", task_id)
        goal = check_cell("goal", goal, self.grid_size)
        urgency = check_real("urgency", urgency, 0.0, 1.0, lo_open=True)
        payload_req = check_real("payload_req", payload_req, 0.0, 1e4)
        deadline_steps = check_int("deadline_steps", deadline_steps, 1, 10**7)
        value = check_real("value", value, 0.0, 1e9)
        now = check_time("now", now)
        zone_safe = check_bool("zone_safe", zone_safe)
        region_radius = check_real("region_radius", region_radius, 0.0, 2.0 * self.grid_size)
        if task_id in self.tasks or task_id in self._gone:
            raise Rejected(DUPLICATE_ID, "task_id", f"{task_id!r} already submitted")
        if len(self.live if not self.keep_finished else self.tasks) >= self.max_tasks:
            raise Rejected(CAPACITY, "task_id", f"task pool full ({self.max_tasks})")
        task = Task(task_id, goal, urgency, payload_req, deadline_steps, value, now, zone_safe,
                    pheromone=self.tau0, region_radius=region_radius)
        task.history.append(HistoryEntry(now, S.QUEUED, None, "submitted"))
        self.tasks[task_id] = self.live[task_id] = task
        return task

    def get(self, task_id: object) -> Task:
        if not isinstance(task_id, str) or task_id not in self.tasks:
            shown = task_id if isinstance(task_id, str) and len(task_id) <= 64 else "<id>"
            raise Rejected(UNKNOWN_TASK, "task_id", f"{shown!r} is not in the pool")
        return self.tasks[task_id]

    @staticmethod
    def check_transition(task: Task, new: TaskState) -> None:
        if new not in TRANSITIONS[task.state]:
            raise Rejected(ILLEGAL_TRANSITION, "task.state",
                           f"{task.task_id}: {task.state.value} -> {new.value} not allowed")

    def transition(self, task: Task, new: TaskState, now: float, uav: Optional[str],
                   reason: str, counted: bool = True) -> None:
        """Move a task to a new state (legal transitions only) and record it. counted: a move
        to reassigned uses one of the task's re-dispatches (False: a handback, issue 29)."""
        self.check_transition(task, new)
        task.state = new
        if new is S.ASSIGNED:
            task.uav = uav
        if new is S.REASSIGNED:
            task.excluded.add(uav)
            task.reassign_count += int(counted)
            task.uav = None
        if new is S.COMPLETED:
            task.delivered_at = now
        task.history.append(HistoryEntry(now, new, uav, reason))
        if new in TERMINAL_STATES:
            self.live.pop(task.task_id, None)
            self.recent.append(task)
            if len(self.recent) > RECENT:
                self._let_go(self.recent.popleft())

    def _let_go(self, task: Task) -> None:
        if self.keep_finished:
            return
        from .ops_metrics import busy_ticks   # it reads TaskState
        del self.tasks[task.task_id]
        self._gone.add(task.task_id)
        self.done.append(Done(task.task_id, task.state, task.created_at, task.due_at, task.delivered_at,
                              task.value, busy_ticks([task], task.history[-1].time)))

    def all(self) -> list:
        """Every task of the episode, by id: the Done records and the Tasks still held."""
        return sorted(self.done + list(self.tasks.values()), key=lambda t: t.task_id)

    def open_tasks(self) -> list[Task]:
        """Tasks waiting for a UAV, sorted by id so arrival order cannot change a result."""
        return sorted((t for t in self.live.values() if t.state in OPEN_STATES),
                      key=lambda t: t.task_id)

    def view(self) -> list[Task]:
        """What the task pool message carries: every unfinished task and the last RECENT to
        finish, by id."""
        return sorted({**{t.task_id: t for t in self.recent}, **self.live}.values(), key=lambda t: t.task_id)

    def expire_overdue(self, now: float) -> list[Task]:
        """Expire every non-terminal task whose deadline has passed."""
        out = []
        for task in sorted(self.live.values(), key=lambda t: t.task_id):
            if now >= task.due_at:
                self.transition(task, S.EXPIRED, now, task.uav, "deadline passed")
                out.append(task)
        return out

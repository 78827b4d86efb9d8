"""What a viewer of a run knows, built from the system's topics (no rclpy; plain values in).

One Scene is fed by the viz node (live) and by bag_render (from a recording) through
sim_world.viz.feed, so the two show the same thing. Codes (UAV and task states) are the
uav_crowd_msgs constants, passed in as ints.

Routes: the agents do not publish theirs; a route travels only in the planner's response,
which service introspection puts on /planner/plan_route/_service_event without naming the
client. A UAV asks for it at the tick of its assignment, from the cell it is in then to the
task goal, so a response whose first and last cells are a pending assignment's (cell, goal)
is that UAV's route (two UAVs in one cell with one goal would get interchangeable routes).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

from .style import TASK_COMPLETED

Cell = Tuple[int, int]
TRAIL_LEN = 40   # cells of trail kept per UAV (the renderer and the markers draw these)


@dataclass
class GridView:
    size: int
    obstacles: List[Cell]
    restricted: List[Cell]
    penalty_zones: bool          # restricted cells cost extra (else they may not be entered)
    region_center: Cell
    region_radius: float
    t_max: int


@dataclass
class UavView:
    uav_id: str
    cell: Cell
    energy: float = 1.0
    alive: bool = True
    active: bool = False
    state: int = 0               # UavStatus.STATE_*
    rep: float = math.nan
    task_id: str = ""
    owner_kind: str = ""         # individual | enterprise | public; "" unknown
    trail: List[Cell] = field(default_factory=list)


@dataclass
class TaskView:
    task_id: str
    goal: Cell
    radius: float
    urgency: float
    state: int                   # Task.TASK_*
    assigned_uav: str = ""


@dataclass
class EpisodeResult:
    episode: int
    success: float = math.nan
    utility: float = math.nan
    gini: float = math.nan
    total_payment: float = math.nan
    payments: Dict[str, float] = field(default_factory=dict)   # uav_id -> R_i


class Scene:
    """The latest map, tick, UAVs, tasks, routes and results of the episode being run."""

    def __init__(self) -> None:
        self.episode: Optional[int] = None
        self.tick: Optional[int] = None
        self.grid: Optional[GridView] = None
        self.uavs: Dict[str, UavView] = {}
        self.tasks: List[TaskView] = []
        self.routes: Dict[str, List[Cell]] = {}
        self.owner_kinds: Dict[str, str] = {}
        self.results: Dict[int, EpisodeResult] = {}
        self._pending: Dict[str, Tuple[Cell, Cell]] = {}   # uav_id -> (start, goal) awaiting a route
        self._unclaimed: List[List[Cell]] = []   # responses that came before their assignment
        self._seen = self._completed = 0   # tasks of the episode seen, and seen delivered

    # ------------------------------------------------------------ inputs
    def set_map(self, episode: int, grid: GridView) -> None:
        """A new episode's map: everything of the last episode but its result goes."""
        self.episode, self.tick, self.grid = int(episode), None, grid
        self.uavs, self.tasks, self.routes, self._pending = {}, [], {}, {}
        self._unclaimed = []
        self._seen = self._completed = 0

    def set_owner_kinds(self, kinds: Dict[str, str]) -> None:
        self.owner_kinds = dict(kinds)
        for u in self.uavs.values():
            u.owner_kind = self.owner_kinds.get(u.uav_id, u.owner_kind)

    def on_tick(self, episode: int, tick: int,
                uavs: Sequence[Tuple[str, Cell, float, bool, bool]]) -> bool:
        """WorldTick: (uav_id, cell, energy, alive, active) in UAV order. False if stale."""
        if episode != self.episode:
            return False
        self.tick = int(tick)
        for uav_id, cell, energy, alive, active in uavs:
            u = self.uavs.get(uav_id)
            if u is None:
                u = self.uavs[uav_id] = UavView(uav_id, cell, owner_kind=self.owner_kinds.get(uav_id, ""))
            if not u.trail or u.trail[-1] != cell:
                u.trail = (u.trail + [cell])[-TRAIL_LEN:]
            u.cell, u.energy, u.alive, u.active = cell, float(energy), bool(alive), bool(active)
        return True

    def on_status(self, episode: int, uav_id: str, state: int, rep: float, task_id: str) -> bool:
        u = self.uavs.get(uav_id)
        if episode != self.episode or u is None:
            return False
        u.state, u.rep, u.task_id = int(state), float(rep), task_id
        return True

    def on_tasks(self, episode: int, tasks: Sequence[TaskView]) -> bool:
        """The task pool view (every tick: the unfinished tasks and the recently finished ones,
        TaskPool.view); False when it is stale or has not changed. Only what it draws is kept:
        a task that left the view is counted (delivered), not remembered."""
        tasks = list(tasks)
        if episode != self.episode or tasks == self.tasks:
            return False
        before = {t.task_id: t.state for t in self.tasks}
        for t in tasks:   # a task leaves the view for good, so one not in the last is new
            self._seen += t.task_id not in before
            self._completed += t.state == TASK_COMPLETED and before.get(t.task_id) != TASK_COMPLETED
        self.tasks = tasks
        return True

    def on_assignments(self, episode: int, assigned: Sequence[Tuple[str, Cell, Sequence[Cell]]],
                       withdrawn: Sequence[str]) -> List[str]:
        """AssignmentArray: (uav_id, goal, waypoints) per assignment, withdrawn uav_ids.
        Returns the UAVs whose route changed."""
        if episode != self.episode:
            return []
        changed = []
        for uav_id in withdrawn:
            self._pending.pop(uav_id, None)
            if self.routes.pop(uav_id, None) is not None:
                changed.append(uav_id)
        for uav_id, goal, waypoints in assigned:
            u = self.uavs.get(uav_id)
            if waypoints:   # route guidance in the dispatch itself
                self.routes[uav_id] = list(waypoints)
            else:
                self.routes.pop(uav_id, None)
                if u is not None:
                    self._pending[uav_id] = (u.cell, goal)
                    self._claim(uav_id)
            changed.append(uav_id)
        return changed

    def _claim(self, uav_id: str) -> None:
        """A response that came before this assignment (topics are not ordered among
        themselves): it is this UAV's route if its ends are the assignment's."""
        for k, waypoints in enumerate(self._unclaimed):
            if (waypoints[0], waypoints[-1]) == self._pending[uav_id]:
                del self._pending[uav_id]
                self.routes[uav_id] = self._unclaimed.pop(k)
                return

    def on_route(self, waypoints: Sequence[Cell]) -> Optional[str]:
        """A planner response: the UAV whose pending request it answers, or None."""
        if not waypoints:
            return None
        ends = (tuple(waypoints[0]), tuple(waypoints[-1]))
        for uav_id, pending in self._pending.items():
            if pending == ends:
                del self._pending[uav_id]
                self.routes[uav_id] = [tuple(c) for c in waypoints]
                return uav_id
        self._unclaimed = self._unclaimed[-63:] + [[tuple(c) for c in waypoints]]   # bounded
        return None

    def end_routes(self) -> List[str]:
        """After a step (WorldTick): routes of UAVs no longer in the air (task ended, stopped)
        are dropped; returns their ids. A UAV assigned at tick t is in the air at t + 1."""
        gone = [i for i in self.routes if i in self.uavs and not self.uavs[i].active]
        for i in gone:
            del self.routes[i]
        return gone

    def on_payments(self, episode: int, payments: Dict[str, float], total: float) -> None:
        r = self.results.setdefault(int(episode), EpisodeResult(int(episode)))
        r.payments, r.total_payment = dict(payments), float(total)

    def on_metrics(self, episode: int, success: float, utility: float, gini: float) -> None:
        r = self.results.setdefault(int(episode), EpisodeResult(int(episode)))
        r.success, r.utility, r.gini = float(success), float(utility), float(gini)

    # ------------------------------------------------------------ derived
    def delivered(self) -> Tuple[int, int]:
        """(completed tasks, tasks) of the episode so far."""
        return self._completed, self._seen

    def result(self) -> Optional[EpisodeResult]:
        return None if self.episode is None else self.results.get(self.episode)

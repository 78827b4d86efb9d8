"""One UAV agent's side of a lockstep episode (docs/lockstep.md, per tick steps 2 and 4). No rclpy.

The agent node and the in-process runner both drive one AgentEpisode per UAV and episode,
with the same events in the same order; each rule of the agent's tick lives here once:
  registered(rep)              the registration answer (None: refused, or none came)
  on_tick(t, me)               its WorldTick t entry -> the signed reports to send: a finished
                               task's status and outcome, then the tick status
  on_assignments(t, ...)       AssignmentArray t -> a RouteRequest when the action must wait
                               for a route (a new task's, or a re-plan: UavMission.replan_reason),
                               else None (act now)
  on_map_version(v, blocked)   the map changed: the route of the old version is not followed
  on_route(token, route, why)  the planner's answer (None: no route, fly to the task goal)
  route_failed(token, why)     no answer in time: the policy alone (counted)
  steer(others)                the local goal the policy steers to this tick (None: not flying,
                               or held on the ground by the take-off rule; others: the cells
                               of the other UAVs in the air)
  act(action)                  the policy's action -> the Intent the world applies
The drivers only move these events (ROS topics, services and timers; or function calls).
"""
from __future__ import annotations

import collections
import math
from dataclasses import dataclass
from typing import Iterable, NamedTuple, Optional, Sequence

from edge_orchestrator.core.messages import Participant, SignedEnvelope, outcome_body, status_body
from sim_world.core.lockstep import Intent, UavView
from sim_world.core.operations import Depot, energy_rule
from uav_agent.core.homing import Homing
from uav_agent.core.mission import Outcome, StepFlags, UavMission
from uav_agent.core.takeoff import ALL_AT_ONCE, TakeoffRule
from uav_crowd_common.names import agent_index, agent_name, task_name
from uav_crowd_common.seeding import rng_for

Cell = tuple[int, int]
STATS = ("registrations", "registration_failures", "ticks_answered", "outcomes", "plans",
         "planner_fallbacks", "assignment_timeouts", "late_assignments", "abandoned_ticks",
         "map_mismatches", "replans", "stale_routes", "takeoff_holds", "handbacks")


class Report(NamedTuple):
    """A signed report to send: kind "status" | "outcome", its body and envelope (and, for an
    outcome, the mission's Outcome: how the task ended)."""

    kind: str
    body: dict
    envelope: SignedEnvelope
    outcome: Optional[Outcome] = None


@dataclass(frozen=True)
class RouteRequest:
    token: int
    start: Cell
    goal: Cell
    seed: int
    task_id: str
    map_version: int = 0


def dispatch_indices(assignments, withdrawals) -> tuple[set, set]:
    """(withdrawn, assigned) UAV indices of one AssignmentArray's (uav_id, task_id, ...) entries."""
    idx = (agent_index(entry[0]) for entry in withdrawals)
    withdrawn = {j for j in idx if j is not None}
    assigned = {j for j in (agent_index(entry[0]) for entry in assignments) if j is not None}
    return withdrawn, assigned


def in_air(active: Sequence[bool], alive: Sequence[bool], withdrawn: Iterable[int],
           assigned: Iterable[int]) -> list[bool]:
    """Which UAVs are in the air when the agents act: WorldTick `active`, minus the UAVs whose
    task was withdrawn, plus the newly assigned ones that are alive (withdraw, then assign)."""
    air = [bool(a) for a in active]
    for j in withdrawn:
        if 0 <= j < len(air):
            air[j] = False
    for j in assigned:
        if 0 <= j < len(air) and alive[j]:
            air[j] = True
    return air


def flags_of(view) -> StepFlags:
    """StepFlags of one UAV's WorldTick entry (the step that ended at the tick)."""
    return StepFlags(reached=bool(view.reached), delivery_failed=bool(view.delivery_failed),
                     collided=bool(view.collided), crashed=bool(view.crashed),
                     out_of_energy=bool(view.out_of_energy))


class _Tick:
    """The tick being answered."""

    def __init__(self, t: int, me: UavView):
        self.t, self.me = int(t), me
        self.withdrawn: set = set()
        self.assigned: set = set()
        self.booked = False       # its AssignmentArray applied
        self.answered = False     # its action sent (or given up on)
        self.plan_token = None    # the route request its action waits for


class AgentEpisode:
    """UAV `index` in episode spec; planner: None (fly to the task goal) or an algorithm name."""

    def __init__(self, spec, index: int, participant: Participant, lookahead: int = 3,
                 planner: Optional[str] = None, stats: Optional[collections.Counter] = None,
                 map_version: Optional[int] = None, off_route: int = 2,
                 takeoff: TakeoffRule = ALL_AT_ONCE):
        """map_version: of the map flown (default the spec's grid's); off_route: UavMission's k;
        takeoff: when it may first leave the ground (uav_agent.core.takeoff)."""
        self.spec, self.index, self.k = spec, int(index), int(spec.episode_index)
        self.uav_id = agent_name(index)
        self.participant = participant
        self.planner = planner
        self.profile = spec.uavs[index]
        self.dropout = int(spec.dropout_tick[index])
        self.tasks = {task_name(t.task_id): t for t in spec.tasks}
        self.mission = UavMission(lookahead, off_route)
        # a rule that clears every UAV at tick 0 holds none: in the air from the start
        self.takeoff, self.airborne = takeoff, takeoff.gap == 0 and takeoff.clearance == 0
        self.mission.map_version = int(spec.grid.version if map_version is None else map_version)
        self.blocked = spec.grid.blocked()
        self.plan_rng = rng_for(spec.seed, spec.episode_index, "planner", index)
        self.stats = stats if stats is not None else collections.Counter()
        self.warnings: list[str] = []   # for the driver to log
        self.rep = float(self.profile.rep_prior)
        self.registered = False         # answered (or given up on): ticks may be answered
        self.silent = self.done = False
        self.tick: Optional[_Tick] = None
        self.pending: Optional[RouteRequest] = None
        self._tokens = 0
        self._task_start = None         # (energy at the start, steps flown, cells flown)
        self._last_cell: Optional[Cell] = None
        self._flew = False              # the last action flew: a step on the task was taken
        self._new_target = False        # a task taken whose target the world has not been told
        self._used_planner = False      # the current task follows a planner route
        depot = Depot.of(spec)
        # operations: fly home idle; turn back with the task when the trip would eat the reserve
        self.energy = energy_rule(spec)
        self.home = Homing(depot, self.energy, lookahead) if depot is not None else None

    # ---- registration -----------------------------------------------------------------
    def registered_with(self, rep: Optional[float], why: str = "") -> None:
        self.registered = True
        if rep is not None:
            self.stats["registrations"] += 1
            self.rep = float(rep)
        else:
            self.stats["registration_failures"] += 1
            self.warnings.append(f"episode {self.k}: registration of {self.uav_id} failed: {why}")

    # ---- WorldTick t ----------------------------------------------------------------------
    def on_tick(self, t: int, me: UavView) -> list[Report]:
        """The reports this UAV sends at tick t ([] from its dropout tick on: silent for good)."""
        if self.tick is not None:
            self.abandon_tick()
        if t >= self.dropout:
            self.silent, self.pending = True, None
            return []
        cell, energy = (int(me.cell[0]), int(me.cell[1])), float(me.energy)
        if self._task_start is not None and self._flew:
            e0, n, d = self._task_start
            self._task_start = (e0, n + 1, d + math.dist(cell, self._last_cell))
        self._last_cell = cell
        held = self.mission.task_id
        outcome = self.mission.after_step(flags_of(me)) if held is not None else None
        out = []
        if outcome is not None:
            self.stats["outcomes"] += 1
            out.append(self._status(t, cell, energy, held))
            e0, n, d = self._task_start or (energy, 0, 0.0)
            body = outcome_body(uav_id=self.uav_id, episode=self.k, tick=t, task_id=outcome.task_id,
                                success=outcome.success, collision=outcome.collision, dropout=False,
                                steps=n, energy_used=min(max(e0 - energy, 0.0), 1.0),
                                distance=max(d, 0.0))
            out.append(Report("outcome", body, self.participant.sign(body), outcome))
            self._task_start = None
        elif held is not None and self.energy is not None and self.energy.must_turn_back(
                cell, self.mission.goal, energy, self.profile.energy_capacity):
            out.extend(self._hand_back(t, cell, energy, held))
        out.append(self._status(t, cell, energy, self.mission.task_id))
        self.tick = _Tick(t, me)
        return out

    def _hand_back(self, t: int, cell: Cell, energy: float, task_id: str) -> list[Report]:
        """The task cannot be finished with the reserve kept (EnergyRule.must_turn_back): its
        status, then the handback; the UAV flies to recharge (issue 29)."""
        self.stats["handbacks"] += 1
        self.warnings.append(f"{self.uav_id} {task_id}: energy {energy:.3f} cannot finish the trip "
                             f"and keep the reserve {self.energy.reserve:g}; handed back, flying to recharge")
        status = self._status(t, cell, energy, task_id)
        e0, n, d = self._task_start or (energy, 0, 0.0)
        body = outcome_body(uav_id=self.uav_id, episode=self.k, tick=t, task_id=task_id, success=False,
                            collision=False, dropout=False, steps=n,
                            energy_used=min(max(e0 - energy, 0.0), 1.0), distance=max(d, 0.0), handback=True)
        self.mission.withdraw()
        self._task_start, self._used_planner, self._new_target, self.pending = None, False, False, None
        return [status, Report("outcome", body, self.participant.sign(body),
                               Outcome(task_id, "handed_back", False, False))]

    def _status(self, t: int, cell: Cell, energy: float, task_id: Optional[str]) -> Report:
        task = self.tasks.get(task_id) if task_id else None
        body = status_body(uav_id=self.uav_id, episode=self.k, tick=t, cell=cell,
                           energy=min(max(energy, 0.0), 1.0),
                           payload=float(task.payload) if task is not None else 0.0,
                           available=not self.mission.grounded, task_id=task_id)
        return Report("status", body, self.participant.sign(body))

    def abandon_tick(self) -> None:
        """A newer tick (or episode) came while this one was unanswered: the world went on."""
        tick, self.tick = self.tick, None
        if tick is not None and not tick.answered:
            self.stats["abandoned_ticks"] += 1
            if tick.plan_token is not None:
                self.pending = None
                self._fallback("the world moved on before the route came")

    # ---- AssignmentArray t ------------------------------------------------------------------
    def on_assignments(self, assignments, withdrawals, done: bool, late: bool = False,
                       indices: Optional[tuple] = None) -> Optional[RouteRequest]:
        """Withdrawals, then the new assignments ((uav_id, task_id, goal) each). late: the tick
        was already answered (no route: the tick is gone; the next action tells the world).
        indices: dispatch_indices of these, when the caller has them already (the runner)."""
        tick = self.tick
        tick.booked = True
        if late:
            self.stats["late_assignments"] += 1
        if done:
            self.done, self.pending = True, None
            tick.answered = True
            return None
        tick.withdrawn, tick.assigned = indices or dispatch_indices(assignments, withdrawals)
        for uav_id, task_id, *_ in withdrawals:
            if uav_id == self.uav_id and self.mission.task_id == task_id:
                self.mission.withdraw()
                self._task_start, self._used_planner, self._new_target = None, False, False
                self.pending = None
        request = None
        for uav_id, task_id, goal in assignments:
            if uav_id != self.uav_id:
                continue
            task = self.tasks.get(task_id)
            goal = task.goal if task is not None else (int(goal[0]), int(goal[1]))
            self.mission.assign(task_id, goal, None)
            self._new_target, self._used_planner, self.pending = True, False, None
            self._task_start, self._flew = (float(tick.me.energy), 0, 0.0), False
            if self.home is not None:
                self.home.away()
            if self.planner is not None:
                request = self._request(task_id, late, f"assignment of {task_id} came after the tick")
        if request is None and self.pending is None and self.planner is not None and not late:
            why = self.mission.replan_reason(tick.me.cell, self.blocked)
            if why is not None:   # a re-plan from here
                self.stats["replans"] += 1
                self.warnings.append(f"{self.uav_id} {self.mission.task_id}: re-plan: {why}")
                request = self._request(self.mission.task_id, False, "")
        self.pending = request
        if request is not None:
            tick.plan_token = request.token
        return request

    def _request(self, task_id: str, late: bool, why_late: str) -> Optional[RouteRequest]:
        """A route request from this tick's cell to the task goal (None, counted, when late)."""
        seed = int(self.plan_rng.integers(0, 2**31 - 1))   # one draw per plan
        if late:
            self._fallback(why_late)
            return None
        self._tokens += 1
        start = (int(self.tick.me.cell[0]), int(self.tick.me.cell[1]))
        return RouteRequest(self._tokens, start, self.mission.goal, seed, task_id, self.mission.map_version)

    def on_map_version(self, version: int, blocked) -> None:
        """The world's map is now `version` (blocked: its (G, G) cells a UAV may not enter):
        a route planned on another version is re-planned, never followed."""
        self.mission.map_version, self.blocked = int(version), blocked

    def assignments_timed_out(self, waited_s: float) -> bool:
        """No AssignmentArray in time: True when the tick is to be answered on the current mission."""
        tick = self.tick
        if tick is None or tick.booked or tick.answered:
            return False
        self.stats["assignment_timeouts"] += 1
        self.warnings.append(f"episode {self.k} tick {tick.t}: no assignments within {waited_s} s; "
                             "acting on the current mission")
        return True

    # ---- routes ---------------------------------------------------------------------------
    def on_route(self, token: int, route: Optional[list], why: str = "") -> bool:
        """The planner's answer; True when the tick's action may now be taken."""
        if self.pending is None or self.pending.token != token:
            return False   # too late: the UAV already flies on the policy alone
        task_id, version, self.pending = self.pending.task_id, self.pending.map_version, None
        mission = self.mission
        if mission.task_id == task_id and version != mission.map_version:
            self.stats["stale_routes"] += 1   # never followed: re-planned at the next tick
            self.warnings.append(f"{task_id}: route for map version {version}, the map is {mission.map_version}")
            mission.set_route(None, planned=True)
        elif mission.task_id == task_id:
            ok = bool(route)
            if not ok:
                self.warnings.append(f"{task_id}: no route ({why}); flying to the task goal")
            mission.set_route(route if ok else [mission.goal], planned=ok)
            self._used_planner = ok
        return self._resume(token)

    def route_failed(self, token: int, why: str) -> bool:
        """No answer in time; True when the tick's action may now be taken."""
        if self.pending is None or self.pending.token != token:
            return False
        self.pending = None
        self._fallback(why)
        return self._resume(token)

    def _fallback(self, why: str) -> None:
        self.stats["planner_fallbacks"] += 1
        self.warnings.append(f"{self.uav_id} {self.mission.task_id}: {why}; flying on the policy alone")

    def _resume(self, token: int) -> bool:
        if self.tick is not None and self.tick.plan_token == token:
            self.tick.plan_token = None
            return not self.tick.answered
        return False

    # ---- acting ---------------------------------------------------------------------------
    def steer(self, others: Iterable = ()) -> Optional[Cell]:
        """The local goal of this tick's action (once per tick), None when not flying: no task
        (in operations mode it flies home), or on the ground until the take-off rule clears it
        (others: cells of UAVs in the air)."""
        if not self.mission.flying:
            homing = self.home is not None and not self.mission.grounded
            return self.home.steer(self.tick.me) if homing else None
        if not self.airborne:
            self.airborne = self.takeoff.cleared(self.index, self.tick.t, self.tick.me.cell, others)
            if not self.airborne:
                self.stats["takeoff_holds"] += 1
                return None
        return self.mission.local_goal(self.tick.me.cell)

    def act(self, action: int) -> Intent:
        """This tick's answer: the policy's action (0 when not flying) and the mission."""
        tick, mission = self.tick, self.mission
        tick.answered = True
        flying = mission.flying and self.airborne
        new = self._new_target and flying
        intent = Intent(int(action) if flying else 0, flying, new, mission.goal or (0, 0), 0.0,
                        flying and self._used_planner)
        if not mission.flying and self.home is not None:   # operations: home, or on the way there
            flying = not mission.grounded and self.home.steer(tick.me) is not None
            intent = self.home.intent(action, flying)
        self._new_target = self._new_target and not new
        self._flew = flying
        self.stats["ticks_answered"] += 1
        return intent

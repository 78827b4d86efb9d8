"""ROS messages <-> the agent's lockstep state (docs/lockstep.md), no node state here.

The agent reports what the in-process runner reports (uav_crowd_eval.runner): status
fields as `_Episode.report_statuses` / `_Episode.outcome` fill them, and its observation
from `observe_one` with the others in the air as the runner's BatchWorld has them after
this tick's assignments and withdrawals.
"""
from __future__ import annotations

from typing import Iterable, Optional

import numpy as np

from uav_crowd_msgs.msg import Cell, TaskOutcome, UavAction, UavProfile as UavProfileMsg, UavStatus
from uav_crowd_msgs.srv import PlanRoute, RegisterUav

from sim_world.core.observation import observe_one
from uav_agent.core.mission import StepFlags

OWNER_CODES = {"individual": UavProfileMsg.OWNER_INDIVIDUAL, "enterprise": UavProfileMsg.OWNER_ENTERPRISE,
               "public": UavProfileMsg.OWNER_PUBLIC}
PLANNER_CODES = {"GA": PlanRoute.Request.ALGO_GA, "ACO": PlanRoute.Request.ALGO_ACO,
                 "GA_ACO": PlanRoute.Request.ALGO_GA_ACO, "ASTAR": PlanRoute.Request.ALGO_ASTAR}
PLANNERS = ("none",) + tuple(PLANNER_CODES)


def cell_msg(cell) -> Cell:
    return Cell(x=int(cell[0]), y=int(cell[1]))


def cell_of(msg: Cell) -> tuple[int, int]:
    return int(msg.x), int(msg.y)


def flags_of(view) -> StepFlags:
    """StepFlags of one UavObservation entry of a WorldTick (the step that ended at the tick)."""
    return StepFlags(reached=bool(view.reached), delivery_failed=bool(view.delivery_failed),
                     collided=bool(view.collided), crashed=bool(view.crashed),
                     out_of_energy=bool(view.out_of_energy))


def uav_index(uav_id: str, prefix: str) -> Optional[int]:
    """i of "<prefix><i>", else None."""
    tail = uav_id[len(prefix):] if uav_id.startswith(prefix) else ""
    return int(tail) if tail.isdigit() else None


def others_in_air(views, me: int, withdrawn: Iterable[int] = (), assigned: Iterable[int] = ()) -> list:
    """Cells of the other UAVs in the air after this tick's dispatch, as the runner's world has
    them: WorldTick `active`, minus UAVs whose task was withdrawn, plus newly assigned ones
    that are alive (the runner deactivates, then activates, in that order)."""
    air = {j for j, v in enumerate(views) if v.active}
    air -= set(withdrawn)
    air |= {j for j in assigned if 0 <= j < len(views) and views[j].alive}
    air.discard(me)
    return [cell_of(views[j].cell) for j in sorted(air)]


def observation(blocked: np.ndarray, views, me: int, goal, field: np.ndarray,
                withdrawn: Iterable[int] = (), assigned: Iterable[int] = ()) -> np.ndarray:
    """This UAV's o_t (OBS_DIM,) float32: the runner's build_observations row (rep None -> 1.0)."""
    v = views[me]
    return observe_one(blocked, cell_of(v.cell), goal, float(v.energy), None,
                       others_in_air(views, me, withdrawn, assigned), field)


def profile_msg(uav_id: str, profile) -> UavProfileMsg:
    """A scenario UavProfile (sim_world.core.scenario) as RegisterUav carries it."""
    return UavProfileMsg(uav_id=uav_id, owner_kind=OWNER_CODES[profile.owner_kind],
                         payload_capacity_kg=float(profile.payload_capacity),
                         energy_capacity=float(profile.energy_capacity), rep_prior=float(profile.rep_prior))


def register_request(episode: int, uav_id: str, profile, token: str) -> RegisterUav.Request:
    return RegisterUav.Request(episode=int(episode), profile=profile_msg(uav_id, profile), credential=token)


def status_msg(uav_id: str, episode: int, tick: int, cell, energy: float, payload: float,
               task_id: Optional[str], available: bool, rep: float, stamp) -> UavStatus:
    """An unsigned status. `available` travels as state IDLE (signed as available = true,
    as the runner reports a UAV that is not grounded, flying or not); STOPPED otherwise."""
    return UavStatus(stamp=stamp, uav_id=uav_id, episode=int(episode), tick=int(tick), cell=cell_msg(cell),
                     energy=float(min(max(energy, 0.0), 1.0)), payload_kg=float(payload),
                     state=UavStatus.STATE_IDLE if available else UavStatus.STATE_STOPPED,
                     rep=float(rep), task_id=task_id or "")


def outcome_msg(uav_id: str, episode: int, tick: int, outcome, steps: int, energy_used: float,
                distance: float, stamp) -> TaskOutcome:
    """An unsigned outcome of a uav_agent.core.mission.Outcome (never a dropout: a dropped
    UAV is silent)."""
    return TaskOutcome(stamp=stamp, episode=int(episode), tick=int(tick), uav_id=uav_id,
                       task_id=outcome.task_id, success=bool(outcome.success),
                       collision=bool(outcome.collision), dropout=False, steps=int(steps),
                       energy_used=float(min(max(energy_used, 0.0), 1.0)), distance=float(max(distance, 0.0)))


def action_msg(uav_id: str, episode: int, tick: int, action: int, flying: bool, new_target: bool,
               target, used_planner: bool, stamp) -> UavAction:
    return UavAction(stamp=stamp, episode=int(episode), tick=int(tick), uav_id=uav_id, action=int(action),
                     flying=bool(flying), new_target=bool(new_target),
                     target=cell_msg(target if target is not None else (0, 0)), target_radius=0.0,
                     used_planner=bool(used_planner))


def plan_request(map_version: int, start, goal, planner: str, budget_s: float, seed: int
                 ) -> PlanRoute.Request:
    """A PlanRoute request as the runner calls plan_route (default weights: all lambdas 0)."""
    return PlanRoute.Request(map_version=int(map_version), start=cell_msg(start), goal=cell_msg(goal),
                             algorithm=PLANNER_CODES[planner], time_budget_s=float(budget_s), seed=int(seed))


def route_of(res: PlanRoute.Response, goal) -> tuple[list, bool]:
    """(route, planned): the waypoints of a successful plan, else [goal] as the runner does."""
    if res.success and len(res.waypoints) > 0:
        return [cell_of(c) for c in res.waypoints], True
    return [(int(goal[0]), int(goal[1]))], False

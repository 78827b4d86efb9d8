"""ROS messages <-> the agent core (uav_agent.core.agent_core), no node state here.

The signed status and outcome messages are edge_orchestrator.conversions' (one signing
definition); this module converts the rest: WorldTick entries to the core's UavView, the
AssignmentArray entries, the action, registration and route requests and replies, and the
observation (observe_uav, the policy's mode) with the UAVs in the air as agent_core.in_air has them.
"""
from __future__ import annotations

from typing import Iterable, Optional

import numpy as np

from uav_crowd_msgs.msg import Cell, UavAction, UavProfile as UavProfileMsg
from uav_crowd_msgs.srv import PlanRoute, RegisterUav

from sim_world.core.lockstep import UavView
from sim_world.core.observation import ObservationSpec, observe_uav
from uav_agent.core.agent_core import in_air
from uav_agent.core.air_index import AirIndex

OWNER_CODES = {"individual": UavProfileMsg.OWNER_INDIVIDUAL, "enterprise": UavProfileMsg.OWNER_ENTERPRISE,
               "public": UavProfileMsg.OWNER_PUBLIC}
PLANNER_CODES = {"GA": PlanRoute.Request.ALGO_GA, "ACO": PlanRoute.Request.ALGO_ACO,
                 "GA_ACO": PlanRoute.Request.ALGO_GA_ACO, "ASTAR": PlanRoute.Request.ALGO_ASTAR}
PLANNERS = ("none",) + tuple(PLANNER_CODES)


def cell_msg(cell) -> Cell:
    return Cell(x=int(cell[0]), y=int(cell[1]))


def cell_of(msg: Cell) -> tuple[int, int]:
    return int(msg.x), int(msg.y)


def view_of(entry) -> UavView:
    """The core's UavView of one UavObservation entry of a WorldTick."""
    return UavView(cell_of(entry.cell), float(entry.energy), bool(entry.in_contact), bool(entry.alive),
                   bool(entry.active), bool(entry.reached), bool(entry.delivery_failed),
                   bool(entry.collided), bool(entry.crashed), bool(entry.out_of_energy), bool(entry.dropped))


def map_differs(msg, spec) -> Optional[str]:
    """Why the world's GridMap is not the map derived here for the episode, or None."""
    from sim_world.conversions import grid_map_from_msg

    try:
        grid = grid_map_from_msg(msg)
    except ValueError as err:
        return f"bad map message: {err}"
    if (grid.size == spec.grid.size and np.array_equal(grid.blocked(), spec.grid.blocked())
            and int(msg.t_max) == int(spec.config.t_max)):
        return None
    return ("the world's map differs from the one derived here (scenario, seed and n_uavs must "
            "match the world's)")


def assignments_of(entries) -> list:
    """(uav_id, task_id, goal) of each TaskAssignment (assignments or withdrawals)."""
    return [(e.uav_id, e.task_id, cell_of(e.goal)) for e in entries]


def observation(grid, views, me: int, goal, spec: ObservationSpec, field_of=None,
                withdrawn: Iterable[int] = (), assigned: Iterable[int] = (), others=None) -> np.ndarray:
    """This UAV's o_t in the policy's mode: the runner's observe() row (rep None -> 1.0).
    field_of(goal): the BFS distance field to goal (bfs_oracle only). others: the cells of
    the other UAVs in the air near it (AirIndex.near, reach >= observation_reach(spec));
    None: found from views."""
    v = views[me]
    if others is None:
        others = others_in_air(views, me, withdrawn, assigned)
    return observe_uav(spec, grid, cell_of(v.cell), goal, float(v.energy), None, others, field_of)


def observation_reach(spec: ObservationSpec) -> int:
    """How far (Chebyshev cells) o_t sees other UAVs: the local window's radius, else the
    oracle's 8 neighbours."""
    return int(spec.radius) if spec.mode == "local" else 1


def others_in_air(views, me: int, withdrawn: Iterable[int] = (), assigned: Iterable[int] = ()) -> list:
    """The cells of the UAVs other than `me` in the air when the agents act (agent_core.in_air)."""
    air = in_air([v.active for v in views], [v.alive for v in views], withdrawn, assigned)
    return [cell_of(views[j].cell) for j, up in enumerate(air) if up and j != me]


_held_index = (None, None, None)   # (WorldTick, key, AirIndex): swapped whole (executor threads)


def air_index(msg, withdrawn: Iterable[int] = (), assigned: Iterable[int] = ()) -> AirIndex:
    """The AirIndex of a WorldTick and its tick's dispatch, built once for all the agents of a
    process that take the same message (uav_agent.shared hands them one object)."""
    global _held_index
    key = (tuple(sorted(withdrawn)), tuple(sorted(assigned)))
    held = _held_index
    if held[0] is msg and held[1] == key:
        return held[2]
    uavs = msg.uavs
    index = AirIndex([(u.cell.x, u.cell.y) for u in uavs], [u.active for u in uavs],
                     [u.alive for u in uavs], *key)
    _held_index = (msg, key, index)
    return index


def profile_msg(uav_id: str, profile) -> UavProfileMsg:
    """A scenario UavProfile (sim_world.core.scenario) as RegisterUav carries it."""
    return UavProfileMsg(uav_id=uav_id, owner_kind=OWNER_CODES[profile.owner_kind],
                         payload_capacity_kg=float(profile.payload_capacity),
                         energy_capacity=float(profile.energy_capacity), rep_prior=float(profile.rep_prior))


def register_request(episode: int, uav_id: str, profile, token: str) -> RegisterUav.Request:
    return RegisterUav.Request(episode=int(episode), profile=profile_msg(uav_id, profile), credential=token)


def action_msg(uav_id: str, episode: int, tick: int, intent, stamp) -> UavAction:
    """The UavAction of the core's Intent."""
    return UavAction(stamp=stamp, episode=int(episode), tick=int(tick), uav_id=uav_id,
                     action=int(intent.action), flying=bool(intent.flying),
                     new_target=bool(intent.new_target), target=cell_msg(intent.target),
                     target_radius=float(intent.target_radius), used_planner=bool(intent.used_planner))


def plan_request(map_version: int, start, goal, planner: str, budget_s: float, seed: int
                 ) -> PlanRoute.Request:
    """A PlanRoute request as the runner calls plan_route (default weights: all lambdas 0)."""
    return PlanRoute.Request(map_version=int(map_version), start=cell_msg(start), goal=cell_msg(goal),
                             algorithm=PLANNER_CODES[planner], time_budget_s=float(budget_s), seed=int(seed))


def route_of(res: PlanRoute.Response) -> Optional[list]:
    """The waypoints of a successful plan, else None (the core flies to the task goal)."""
    if res.success and len(res.waypoints) > 0:
        return [cell_of(c) for c in res.waypoints]
    return None

"""Guidance a myopic policy can follow (UavMission, AgentEpisode, the evaluator's guide): the
local goal L cells ahead on the route, a re-plan when the UAV is more than k cells off it or a
waypoint ahead is blocked, and a route of an old map version never followed."""
import numpy as np
import pytest

from edge_orchestrator.core.credentials import CredentialAuthority, make_throwaway_secret
from edge_orchestrator.core.messages import Participant
from sim_world.core.config import ScenarioConfig
from sim_world.core.lockstep import UavView
from sim_world.core.scenario import sample_episode
from uav_agent.core.agent_core import AgentEpisode
from uav_agent.core.evaluation import run_episodes
from uav_agent.core.mission import UavMission

from eval_helpers import corridor

ROUTE = [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (5, 0)]
OPEN = np.zeros((6, 6), dtype=bool)


def mission(lookahead=2, off_route=1):
    m = UavMission(lookahead, off_route)
    m.assign("t", (5, 0), ROUTE)
    return m


def test_local_goal_is_the_waypoint_lookahead_cells_past_the_furthest_reached():
    m = mission(lookahead=2)
    assert m.local_goal((0, 0)) == (2, 0)
    assert m.local_goal((3, 0)) == (5, 0)
    assert m.local_goal((1, 1)) == (5, 0)   # progress is never lost by leaving the route


def test_replan_only_when_more_than_k_cells_off_the_route():
    m = mission(off_route=1)
    assert m.replan_reason((0, 1), OPEN) is None          # 1 cell off: within k
    why = m.replan_reason((0, 2), OPEN)
    assert why == "2 cells off the route (more than 1)"
    m.local_goal((3, 0))                                  # the route behind no longer counts
    assert m.replan_reason((0, 0), OPEN) == "3 cells off the route (more than 1)"


def test_replan_when_a_waypoint_ahead_is_blocked():
    m = mission(lookahead=2)
    blocked = OPEN.copy()
    blocked[4, 0] = True                                  # beyond the local goal: not yet
    assert m.replan_reason((0, 0), blocked) is None
    blocked[2, 0] = True
    assert m.replan_reason((0, 0), blocked) == "waypoint (2, 0) is blocked"


def test_a_route_of_an_old_map_version_is_never_followed():
    m = mission()
    m.map_version = 1
    assert m.local_goal((0, 0)) == (5, 0)                 # the task goal, not the old route
    assert m.replan_reason((0, 0), OPEN) == "the route is for map version 0, the map is version 1"
    m.set_route(ROUTE)                                    # planned on the current version
    assert m.local_goal((0, 0)) == (2, 0) and m.replan_reason((0, 0), OPEN) is None


def test_no_replan_without_a_planner_route():
    m = UavMission(2, 1)
    m.assign("t", (5, 0))
    assert m.replan_reason((0, 5), OPEN) is None
    m.set_route([(5, 0)], planned=False)                  # the planner found none: fly to the goal
    assert m.replan_reason((0, 5), OPEN) is None
    with pytest.raises(ValueError, match="off_route"):
        UavMission(2, 0)


def _agent(spec):
    cred = CredentialAuthority(make_throwaway_secret()).issue("uav_0", 0.0)
    a = AgentEpisode(spec, 0, Participant(cred), lookahead=2, planner="ASTAR", off_route=1)
    a.registered_with(0.8)
    return a


def _view(cell):
    return UavView(cell, 1.0, True, True, True)


def test_the_agent_asks_for_a_new_route_when_off_route_and_counts_it():
    spec = sample_episode(corridor(), 0, 0)
    a = _agent(spec)
    a.on_tick(0, _view((0, 0)))
    req = a.on_assignments([("uav_0", "task0", (3, 0))], [], False)
    a.on_route(req.token, [(0, 0), (1, 0), (2, 0), (3, 0)])
    a.steer()
    a.act(1)
    a.on_tick(1, _view((0, 1)))                           # 1 cell off: no re-plan
    assert a.on_assignments([], [], False) is None and a.stats["replans"] == 0
    a.act(0)
    a.on_tick(2, _view((0, 2)))                           # 2 cells off
    again = a.on_assignments([], [], False)
    assert again is not None and (again.start, again.goal) == ((0, 2), (3, 0))
    assert a.stats["replans"] == 1 and "re-plan: 2 cells off" in a.warnings[-1]
    assert a.on_route(again.token, [(0, 2), (1, 1), (2, 0), (3, 0)]) is True
    assert a.steer() == (2, 0)


def test_the_agent_never_follows_a_route_planned_on_an_old_map():
    spec = sample_episode(corridor(), 0, 0)
    a = _agent(spec)
    a.on_tick(0, _view((0, 0)))
    req = a.on_assignments([("uav_0", "task0", (3, 0))], [], False)
    assert req.map_version == spec.grid.version
    a.on_map_version(spec.grid.version + 1, spec.grid.blocked())   # the map moved on meanwhile
    assert a.on_route(req.token, [(0, 0), (0, 1), (3, 0)]) is True
    assert a.stats["stale_routes"] == 1 and a.steer() == (3, 0)    # the task goal, not that route
    a.act(0)
    a.on_tick(1, _view((0, 0)))
    again = a.on_assignments([], [], False)
    assert again is not None and again.map_version == spec.grid.version + 1


class _Fixed:
    """A policy that always takes the same action, whatever it sees."""

    action_set = 8

    def __init__(self, action):
        self.action = action

    def act(self, obs):
        return np.full(len(obs), self.action, dtype=np.int64)


def test_the_evaluator_replans_a_uav_that_leaves_its_route():
    from sim_world.core.actions import moves
    cfg = ScenarioConfig(grid_size=12, obstacle_density=0.1, n_uavs=1, t_max=30)
    specs = [sample_episode(cfg, 1_000_003, k) for k in range(4)]
    away = int(np.argmin(moves(8)[:, 1]))   # a fixed move: it leaves any route that does not follow it
    res = run_episodes(_Fixed(away), specs, guidance="ASTAR")
    assert res["replans"].sum() > 0
    assert set(res["failure"]) <= {"", "dead_end", "timeout", "out_of_energy", "crashed"}
    good = run_episodes(_Fixed(away), specs, guidance=None)
    assert good["replans"].sum() == 0

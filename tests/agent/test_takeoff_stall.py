"""The take-off rule (a slot per UAV and a clear sky around it) and UavMission's stall rule
(a UAV that gains no route cell for m ticks steers to the route's next cell), and how the
evaluator flies both."""
import numpy as np
import pytest

from sim_world.core.scenario import sample_episode
from uav_agent.core.evaluation import run_episodes
from uav_agent.core.mission import UavMission
from uav_agent.core.takeoff import ALL_AT_ONCE, TakeoffRule

from eval_helpers import corridor

ROUTE = [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (5, 0)]


def test_each_uav_waits_for_its_slot():
    rule = TakeoffRule(gap=3, clearance=0)
    assert [rule.slot(i) for i in range(3)] == [0, 3, 6]
    assert not rule.cleared(2, 5, (0, 0), [])
    assert rule.cleared(2, 6, (0, 0), [])


def test_no_take_off_while_a_uav_in_the_air_is_within_the_clearance():
    rule = TakeoffRule(gap=0, clearance=1)
    assert not rule.cleared(1, 0, (4, 4), [(5, 5)])        # diagonal neighbour in the air
    assert rule.cleared(1, 0, (4, 4), [(6, 5)])            # two cells away
    assert TakeoffRule(0, 2).cleared(1, 0, (4, 4), [(6, 5)]) is False


@pytest.mark.parametrize("field, kwargs", [("gap", {"gap": -1}), ("clearance", {"clearance": 1.5})])
def test_a_bad_rule_is_refused_naming_the_field(field, kwargs):
    with pytest.raises(ValueError, match=f"takeoff_{field}"):
        TakeoffRule(**kwargs)
    from uav_crowd_eval.methods import MethodConfig
    with pytest.raises(ValueError, match=f"takeoff_{field}"):   # a method is refused when made
        MethodConfig("m", "M", "crowd", "ppo8_oracle", **{f"takeoff_{k}": v for k, v in kwargs.items()})


def test_a_stalled_uav_steers_to_the_next_route_cell_until_it_gains_one():
    m = UavMission(lookahead=3, off_route=2, stall=4)
    m.assign("t", (5, 0), ROUTE)
    assert m.local_goal((0, 0)) == (3, 0)                  # tick 1 on the route's first cell
    goals = [m.local_goal((1, 1)) for _ in range(5)]       # beside the route, no route cell gained
    assert goals[:2] == [(3, 0)] * 2 and goals[2:] == [(1, 0)] * 3   # from the 4th tick on
    assert m.local_goal((1, 0)) == (4, 0)                  # a route cell reached: L again
    never = UavMission(lookahead=3, stall=None)
    never.assign("t", (5, 0), ROUTE)
    assert {never.local_goal((1, 1)) for _ in range(30)} == {(3, 0)}
    with pytest.raises(ValueError, match="stall"):
        UavMission(stall=0)


class _East:
    action_set = 8

    def act(self, obs):
        return np.full(len(obs), 1, dtype=np.int64)   # E: every UAV flies the same way


def _row_of_three():
    # three UAVs in a column at x = 0, the goal (5, 1) east of the middle one
    return [sample_episode(corridor(starts=((0, 0), (0, 1), (0, 2)), goal=(5, 1), size=8), 1_000_003, 0)]


def test_uavs_held_on_the_ground_count_their_wait_in_ticks_not_in_steps():
    specs = _row_of_three()
    held = run_episodes(_East(), specs, takeoff=TakeoffRule(gap=2, clearance=0))
    now = run_episodes(_East(), specs, takeoff=ALL_AT_ONCE)
    assert held["success"][1] == now["success"][1] == 1.0
    assert held["reach_steps"][1] == now["reach_steps"][1] == 5      # the same moves flown
    assert held["reach_ticks"][1] == now["reach_ticks"][1] + 2       # two ticks on the ground
    assert np.array_equal(now["reach_ticks"][[1]], now["reach_steps"][[1]])


def test_the_clearance_keeps_a_uav_down_while_its_neighbour_leaves():
    specs = _row_of_three()
    res = run_episodes(_East(), specs, takeoff=TakeoffRule(gap=0, clearance=1))
    # all three are due at tick 0 and none is in the air yet: all leave at once (uav 1, on the
    # goal's row, is the one that arrives)
    assert res["success"][1] == 1.0 and res["reach_ticks"][1] == res["reach_steps"][1] == 5
    res = run_episodes(_East(), specs, takeoff=TakeoffRule(gap=1, clearance=1))
    # uav 1 is due at tick 1, when uav 0 (in the air, at (1, 0)) is next to it: it leaves at 2
    assert res["success"][1] == 1.0 and res["reach_ticks"][1] == 2 + res["reach_steps"][1] == 7


def test_the_agent_holds_on_the_ground_until_the_rule_clears_it_then_tells_the_world():
    from edge_orchestrator.core.credentials import CredentialAuthority, make_throwaway_secret
    from edge_orchestrator.core.messages import Participant
    from sim_world.core.lockstep import UavView
    from uav_agent.core.agent_core import AgentEpisode

    spec = sample_episode(corridor(starts=((0, 0), (0, 1))), 1_000_003, 0)
    cred = CredentialAuthority(make_throwaway_secret()).issue("uav_1", 0.0)
    a = AgentEpisode(spec, 1, Participant(cred), lookahead=2, takeoff=TakeoffRule(gap=1, clearance=1))
    a.registered_with(0.8)
    intents = []
    for t, others in enumerate([[], [(1, 1)], [(3, 0)]]):   # tick 1: a UAV in the air next to it
        a.on_tick(t, UavView((0, 1), 1.0, True, True, False))
        a.on_assignments([("uav_1", "task0", (3, 0))] if t == 0 else [], [], False)
        goal = a.steer(others)
        intents.append(a.act(4))
        assert (goal is None) == (t < 2)
    assert [i.flying for i in intents] == [False, False, True]
    assert intents[2].new_target and intents[2].action == 4      # the world learns the target now
    assert a.stats["takeoff_holds"] == 2 and a.airborne
    free = AgentEpisode(spec, 1, Participant(cred))                # the default: in the air at once
    assert free.airborne

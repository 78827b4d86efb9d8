"""The agent core (uav_agent.core.agent_core.AgentEpisode): the events both drivers feed it,
without ROS: reports, route requests and replies, fallbacks, late and missing assignments,
withdrawals, dropout. The runner and the agent node share these rules by calling this class."""
import pytest

from edge_orchestrator.core.credentials import CredentialAuthority, make_throwaway_secret
from edge_orchestrator.core.messages import STATE_IDLE, STATE_STOPPED, Participant, decode_payload
from sim_world.core.lockstep import UavView
from sim_world.core.scenario import NEVER, sample_episode
from uav_agent.core.agent_core import AgentEpisode, dispatch_indices, in_air

from eval_helpers import corridor


@pytest.fixture
def spec():
    return sample_episode(corridor(starts=((0, 0), (0, 2))), 0, 0)


def agent(spec, index=0, planner="GA_ACO"):
    cred = CredentialAuthority(make_throwaway_secret()).issue(f"uav_{index}", 0.0)
    a = AgentEpisode(spec, index, Participant(cred), lookahead=2, planner=planner)
    a.registered_with(0.8)
    return a


def view(cell=(0, 0), energy=1.0, **flags):
    base = dict(in_contact=True, alive=True, active=False)
    base.update(flags)
    return UavView(cell, energy, **base)


def test_a_tick_without_a_task_sends_one_signed_idle_status(spec):
    a = agent(spec)
    reports = a.on_tick(0, view())
    assert [r.kind for r in reports] == ["status"]
    body = decode_payload(reports[0].envelope.payload)
    assert body == reports[0].body
    assert body["state"] == STATE_IDLE and body["available"] and "task_id" not in body
    assert a.on_assignments([], [], False) is None
    assert a.steer() is None
    intent = a.act(5)
    assert (intent.action, intent.flying, intent.new_target) == (0, False, False)


def test_an_assignment_asks_for_a_route_and_waits_for_it(spec):
    a = agent(spec)
    a.on_tick(0, view())
    req = a.on_assignments([("uav_0", "task0", (3, 0))], [], False)
    assert req is not None and (req.start, req.goal, req.task_id) == ((0, 0), (3, 0), "task0")
    assert a.on_route(req.token + 1, [(0, 0), (3, 0)]) is False   # another request's answer
    assert a.on_route(req.token, [(0, 0), (1, 0), (2, 0), (3, 0)]) is True
    assert a.steer() == (2, 0)   # lookahead 2 along the route
    intent = a.act(1)
    assert (intent.action, intent.flying, intent.new_target, intent.target, intent.used_planner) == \
        (1, True, True, (3, 0), True)
    a.on_tick(1, view((1, 0), 0.9, active=True))
    a.on_assignments([], [], False)
    a.steer()
    assert a.act(1).new_target is False   # the world was told once


def test_no_route_in_time_flies_on_the_policy_alone_and_is_counted(spec):
    a = agent(spec)
    a.on_tick(0, view())
    req = a.on_assignments([("uav_0", "task0", (3, 0))], [], False)
    assert a.route_failed(req.token, "no route within 1 s") is True
    assert a.stats["planner_fallbacks"] == 1 and "policy alone" in a.warnings[-1]
    assert a.on_route(req.token, [(0, 0), (3, 0)]) is False   # too late
    assert a.steer() == (3, 0)
    assert a.act(2).used_planner is False


def test_a_late_assignment_draws_its_seed_but_asks_for_no_route(spec):
    a, b = agent(spec), agent(spec)
    for x in (a, b):
        x.on_tick(0, view())
    a.act(0)   # answered before its assignments came
    assert a.on_assignments([("uav_0", "task0", (3, 0))], [], False, late=True) is None
    assert a.stats["late_assignments"] == 1 and a.stats["planner_fallbacks"] == 1
    req = b.on_assignments([("uav_0", "task0", (3, 0))], [], False)
    # both drew one seed for the plan: the next plan of each gets the same seed
    assert a.plan_rng.integers(0, 2**31 - 1) == b.plan_rng.integers(0, 2**31 - 1)
    assert req is not None


def test_the_outcome_comes_after_a_status_naming_the_task_then_the_tick_status(spec):
    a = agent(spec, planner=None)
    a.on_tick(0, view(energy=1.0))
    assert a.on_assignments([("uav_0", "task0", (3, 0))], [], False) is None
    for t, cell in ((1, (1, 0)), (2, (2, 0))):
        a.act(1)
        a.on_tick(t, view(cell, 1.0 - 0.1 * t, active=True))
        a.on_assignments([], [], False)
        a.steer()
    a.act(1)
    reports = a.on_tick(3, view((3, 0), 0.7, reached=True))
    assert [r.kind for r in reports] == ["status", "outcome", "status"]
    assert reports[0].body["task_id"] == "task0" and "task_id" not in reports[2].body
    out = reports[1].body
    assert (out["success"], out["steps"], out["distance"]) == (True, 3, 3.0)
    assert out["energy_used"] == pytest.approx(0.3)
    assert [r.envelope.seq for r in reports] == sorted(r.envelope.seq for r in reports)


def test_a_crash_grounds_the_uav_for_good(spec):
    a = agent(spec, planner=None)
    a.on_tick(0, view())
    a.on_assignments([("uav_0", "task0", (3, 0))], [], False)
    a.act(1)
    reports = a.on_tick(1, view((0, 0), 0.9, alive=False, collided=True, crashed=True))
    assert reports[1].body["success"] is False and reports[1].body["collision"] is True
    assert reports[2].body["state"] == STATE_STOPPED and reports[2].body["available"] is False


def test_a_withdrawal_drops_the_task_and_the_pending_route(spec):
    a = agent(spec)
    a.on_tick(0, view())
    req = a.on_assignments([("uav_0", "task0", (3, 0))], [], False)
    a.on_route(req.token, [(0, 0), (3, 0)])
    a.act(1)
    a.on_tick(1, view((1, 0), 0.9, active=True))
    assert a.on_assignments([], [("uav_0", "task0", (3, 0))], False) is None
    assert a.mission.task_id is None and a.steer() is None
    assert a.act(3).flying is False


def test_an_unanswered_tick_is_abandoned_when_the_next_one_comes(spec):
    a = agent(spec)
    a.on_tick(0, view())
    a.on_assignments([("uav_0", "task0", (3, 0))], [], False)   # waits for its route
    a.on_tick(1, view())
    assert a.stats["abandoned_ticks"] == 1 and a.stats["planner_fallbacks"] == 1
    assert a.pending is None


def test_missing_assignments_act_on_the_current_mission_once(spec):
    a = agent(spec)
    a.on_tick(0, view())
    assert a.assignments_timed_out(2.0) is True
    a.act(0)
    assert a.assignments_timed_out(2.0) is False
    assert a.stats["assignment_timeouts"] == 1


def test_from_its_dropout_tick_on_the_uav_is_silent(spec):
    spec.dropout_tick[:] = NEVER
    spec.dropout_tick[0] = 2
    a = agent(spec)
    assert a.on_tick(1, view()) != []
    assert a.on_tick(2, view((0, 0), 1.0, reached=True)) == [] and a.silent


def test_episode_done_answers_the_tick_without_an_action(spec):
    a = agent(spec)
    a.on_tick(0, view())
    assert a.on_assignments([], [], True) is None
    assert a.done and a.tick.answered


def test_who_is_in_the_air_when_the_agents_act():
    withdrawn, assigned = dispatch_indices([("uav_2", "task1", (0, 0)), ("depot", "task2", (0, 0))],
                                           [("uav_0", "task0", (0, 0))])
    assert (withdrawn, assigned) == ({0}, {2})
    # 0 withdrawn, 1 flying on, 2 newly assigned, 3 assigned but dead
    assert in_air([True, True, False, False], [True, True, True, False], {0}, {2, 3}) == \
        [False, True, True, False]


def test_a_uav_whose_trip_would_eat_its_reserve_hands_the_task_back_and_flies_to_recharge():
    """Operations mode (issue 29): the agent's rule is the orchestrator's (EnergyRule)."""
    from sim_world.core.scenario_io import default_scenario
    from uav_crowd_eval.operations import OPS_DEFAULTS, operations_scenario

    sc = operations_scenario(default_scenario().replace(n_uavs=2, **OPS_DEFAULTS), 0.5, 50)
    spec = sample_episode(sc, 1_000_000, 0)
    a = agent(spec, planner=None)
    task = spec.tasks[0]
    home = tuple(int(v) for v in spec.depot)
    a.on_tick(0, view(home))
    a.on_assignments([("uav_0", f"task{task.task_id}", task.goal)], [], False)
    cap, rule, near = spec.uavs[0].energy_capacity, a.energy, tuple(task.goal)
    assert not a.home.depot.home(near)
    enough = rule.reserve + rule.trip(near, task.goal) / cap   # the way home from the goal, and the reserve
    assert [r.kind for r in a.on_tick(1, view(near, energy=enough + 0.01))] == ["status"]
    a.on_assignments([], [], False)
    a.act(0)
    reports = a.on_tick(2, view(near, energy=enough - 0.01))
    assert [r.kind for r in reports] == ["status", "outcome", "status"]
    out = reports[1].body
    assert out["handback"] and not out["success"] and out["task_id"] == f"task{task.task_id}"
    assert decode_payload(reports[1].envelope.payload) == out
    assert reports[1].outcome.kind == "handed_back" and a.stats["handbacks"] == 1
    assert "task_id" not in reports[2].body and not a.mission.flying
    a.on_assignments([], [], False)
    point = rule.nearest_point(near)   # on its way to recharge, along a least-cost path
    way = a.steer()
    assert way == rule.way_home(near, point, a.mission.lookahead) != point
    assert rule.to(point)[way] < rule.to(point)[near]
    assert a.act(3).target == point   # the world is told the trip's point, not the waypoint

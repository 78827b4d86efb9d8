"""Per-field limits (uav_crowd_common.security.limits): one table per message type covering every
field, honest messages of the system's own converters within them, each kind of bad field
refused with its reason and field, and the check never raising."""
from __future__ import annotations

import math

import pytest

import uav_crowd_msgs.msg as msgs
import uav_crowd_msgs.srv as srvs
from builtin_interfaces.msg import Time
from edge_orchestrator.conversions import metrics_to_msg
from sim_world.conversions import grid_map_to_msg, task_msg, tick_msg
from sim_world.core.lockstep import Intent, WorldStepper
from sim_world.core.scenario import sample_episode
from sim_world.core.scenario_io import default_scenario
from uav_agent import conversions as agent_conv
from uav_crowd_common import names
from uav_crowd_common.security.limits import OUT_OF_RANGE, OVERSIZED, TABLES, check
from uav_crowd_msgs.msg import Cell, UavAction, UavObservation, WorldTick
from uav_crowd_msgs.srv import PlanRoute

# every type the system sends (StartEpisode: declared, served by no node)
TYPES = [getattr(msgs, n) for n in dir(msgs) if hasattr(getattr(msgs, n), "get_fields_and_field_types")]
TYPES += [getattr(getattr(srvs, s), part) for s in ("PlanRoute", "RegisterUav", "SubmitTask")
          for part in ("Request", "Response")]


@pytest.mark.parametrize("msg_type", TYPES, ids=lambda t: t.__name__)
def test_each_type_has_one_table_naming_every_field(msg_type):
    assert set(TABLES[msg_type.__name__]) == set(msg_type.get_fields_and_field_types())


@pytest.fixture(scope="module")
def episode():
    spec = sample_episode(default_scenario().replace(n_uavs=3), 0, 0)
    return spec, WorldStepper(spec)


def test_what_the_system_sends_is_within_its_limits(episode):
    spec, stepper = episode
    size = spec.grid.size
    stepper.step({i: Intent(1, True, True, tuple(spec.tasks[0].goal), 0.0) for i in range(3)})
    assert check(tick_msg(stepper, 4, Time()), size) is None
    assert check(grid_map_to_msg(spec.grid, episode=4, t_max=spec.config.t_max)) is None
    assert all(check(task_msg(t), size) is None for t in spec.tasks)
    assert check(agent_conv.plan_request(3, (0, 0), (size - 1, size - 1), "GA_ACO", 0.5, 7), size) is None
    assert check(agent_conv.action_msg("uav_2", 4, 9, Intent(7, True, True, (size - 1, 0), 1.5),
                                       Time()), size) is None

    class Report:   # a centralized baseline's: no Gini (NaN on the wire)
        metrics = type("M", (), dict(success=0.5, utility=-3.0, payment=0.0, gini=None, coll_per_step=0.0,
                                     reach_steps=120.0, energy_left=1.0, v_task=1.0, c_col=4.0,
                                     rejections=0))
    assert check(metrics_to_msg(Report, 4, 1, "centralized_ppo", Time())) is None


def _action(**fields):
    msg = UavAction(uav_id="uav_1", tick=3, action=2, target=Cell(x=5, y=5), target_radius=1.0)
    for k, v in fields.items():
        setattr(msg, k, v)
    return msg


@pytest.mark.parametrize("fields, reason, where", [
    (dict(target=Cell(x=20, y=3)), OUT_OF_RANGE, "UavAction.target.x"),         # outside a 20 x 20 grid
    (dict(target=Cell(x=-1, y=3)), OUT_OF_RANGE, "UavAction.target.x"),
    (dict(target_radius=math.nan), OUT_OF_RANGE, "UavAction.target_radius"),
    (dict(target_radius=math.inf), OUT_OF_RANGE, "UavAction.target_radius"),
    (dict(target_radius=-0.5), OUT_OF_RANGE, "UavAction.target_radius"),
    (dict(action=8), OUT_OF_RANGE, "UavAction.action"),
    (dict(uav_id=""), OUT_OF_RANGE, "UavAction.uav_id"),
    (dict(uav_id="uav 1; rm"), OUT_OF_RANGE, "UavAction.uav_id"),
    (dict(uav_id="u" * 65), OVERSIZED, "UavAction.uav_id"),
    (dict(tick=10**7 + 1), OUT_OF_RANGE, "UavAction.tick"),
])
def test_a_bad_field_is_refused_naming_it(fields, reason, where):
    refusal = check(_action(**fields), grid=20)
    assert refusal is not None and refusal.reason == reason and refusal.text.startswith(where + ":"), refusal
    assert check(_action(), grid=20) is None


def test_arrays_are_bounded_by_the_fleet_and_the_grid():
    obs = UavObservation(uav_id="uav_0", energy=0.5)
    assert check(WorldTick(t_max=10, uavs=[obs] * names.MAX_UAVS)) is None
    assert check(WorldTick(t_max=10, uavs=[obs] * (names.MAX_UAVS + 1))).reason == OVERSIZED
    assert check(WorldTick(t_max=10, uavs=[UavObservation(uav_id="uav_0", energy=1.5)])).text.startswith(
        "WorldTick.uavs[0].energy:")
    res = PlanRoute.Response(waypoints=[Cell()] * (names.MAX_GRID**2 + 1))
    assert check(res).reason == OVERSIZED
    assert check(PlanRoute.Response(waypoints=[Cell(x=3, y=3)], cost_j=math.inf)) is None   # a failed plan


def test_a_map_is_checked_against_its_own_size_and_enums():
    gm = msgs.GridMap(size=8, t_max=50, action_set=8, obstacles=[Cell(x=7, y=7)])
    assert check(gm, grid=4) is None
    gm.obstacles = [Cell(x=8, y=0)]
    assert check(gm).reason == OUT_OF_RANGE
    assert check(msgs.GridMap(size=8, t_max=50, action_set=5)).text.startswith("GridMap.action_set:")
    assert check(msgs.GridMap(size=names.MAX_GRID + 1, t_max=50)).text.startswith("GridMap.size:")


def test_a_type_without_a_table_or_a_broken_object_is_refused_not_raised():
    assert check(Time()).reason == OUT_OF_RANGE
    broken = _action()
    object.__setattr__(broken, "_target", None)   # what a setter would never let through
    assert check(broken).reason == OUT_OF_RANGE


def test_cells_are_checked_against_the_map_of_their_episode():
    from uav_crowd_common.field_limits import FieldLimits

    warned = []
    logger = type("L", (), {"warning": staticmethod(warned.append)})
    secure = type("S", (), {"enabled": False, "node": type("N", (), {"get_logger": staticmethod(lambda: logger)})})
    lim = FieldLimits(secure)
    assert lim.admit(names.WORLD_MAP, msgs.GridMap(episode=3, size=10, t_max=50, action_set=8))
    assert not lim.admit(names.UAV_ACTION, _action(episode=3, target=Cell(x=12, y=0)))   # off episode 3's map
    assert lim.admit(names.UAV_ACTION, _action(episode=4, target=Cell(x=12, y=0)))       # its map not seen yet
    assert lim.admit(names.WORLD_MAP, msgs.GridMap(episode=2, size=4, t_max=50, action_set=8))   # an old map
    assert lim.grid_of(_action(episode=3)) == 10 and len(warned) == 1 and "target.x" in warned[0]


def test_a_shared_message_is_walked_once_per_process_and_again_for_another_grid(monkeypatch):
    from uav_crowd_common import field_limits
    from uav_crowd_common.field_limits import FieldLimits

    walks = []
    real = field_limits.limits.check
    monkeypatch.setattr(field_limits.limits, "check", lambda msg, grid: walks.append(grid) or real(msg, grid))
    logger = type("L", (), {"warning": staticmethod(lambda text: None)})
    secure = type("S", (), {"enabled": False, "node": type("N", (), {"get_logger": staticmethod(lambda: logger)})})
    agents = [FieldLimits(secure) for _ in range(3)]   # three agents of one container
    shared = _action(episode=5, target=Cell(x=9, y=0))
    assert all(lim.admit(names.UAV_ACTION, shared) for lim in agents)
    assert walks == [names.MAX_GRID]                   # one walk for the three
    assert agents[0].admit(names.UAV_ACTION, _action(episode=5, target=Cell(x=9, y=0)))   # a copy
    assert len(walks) == 2
    agents[1].learn(5, 8)                              # this agent knows episode 5's map: 8 x 8
    assert not agents[1].admit(names.UAV_ACTION, shared)
    assert walks[-1] == 8

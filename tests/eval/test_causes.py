"""Every task's cause of loss, and the decompositions of Success, Utility and ReachSteps."""
from types import SimpleNamespace

import numpy as np
import pytest

from sim_world.core.scenario import FixedMap, Task, sample_episode
from uav_crowd_eval.causes import CAUSE_FIELDS, LOSSES, PARTS, attempts, episode_causes, recompose
from uav_crowd_eval.experiments import Cell, episode_row
from uav_crowd_eval.runner import run_episode, run_specs

from uav_agent.core.policy import load_policy

from eval_helpers import corridor

POLICY = load_policy("greedy_direction")   # the `local` rule: hand-checkable flights
NEVER = 10**6


def ev(t, kind, uav=None, task=None):
    return {"t": t, "kind": kind, "uav": uav, "task": task}


def result(events, tasks, trajectories, ticks, t_end, c_col=0.0, payment=0.0):
    metrics = SimpleNamespace(c_col=c_col, payment=payment)
    return SimpleNamespace(events=events, tasks=tasks, t_end=t_end, metrics=metrics,
                           trajectories=[np.array(t) for t in trajectories], ticks=ticks)


def test_each_cause_from_hand_built_events():
    # t0 delivered by uav_0 (2 moves, 1 hover); t1 failed by uav_1, re-dispatched to uav_2 and
    # delivered; t2 held by uav_3, which drops out; t3 never assigned; t4 held at the end
    # (timeout); t5 crashed; t6 battery empty; t7 withdrawn at its deadline
    events = [ev(0, "assign", "uav_0", "t0"), ev(0, "assign", "uav_1", "t1"), ev(0, "assign", "uav_3", "t2"),
              ev(0, "assign", "uav_4", "t4"), ev(0, "assign", "uav_5", "t5"), ev(0, "assign", "uav_6", "t6"),
              ev(0, "assign", "uav_7", "t7"),
              ev(2, "delivery_failed", "uav_1", "t1"), ev(3, "delivered", "uav_0", "t0"),
              ev(3, "redispatch", "uav_2", "t1"), ev(4, "dropout", "uav_3", "t2"),
              ev(4, "crashed", "uav_5", "t5"), ev(5, "out_of_energy", "uav_6", "t6"),
              ev(6, "dropout_detected", "uav_3"), ev(6, "task_withdrawn", "uav_3", "t2"),
              ev(6, "task_withdrawn", "uav_7", "t7"),
              ev(7, "delivered", "uav_2", "t1"), ev(9, "end")]
    still = [[0, 0]] * 2
    traj = [[[0, 0], [1, 0], [1, 0], [2, 0]], still, [[0, 0], [1, 0], [2, 0], [2, 0], [3, 0]]] + [still] * 5
    ticks = [[0, 1, 2], [0], [3, 4, 5, 6]] + [[0]] * 5
    res = result(events, tuple(f"t{k}" for k in range(8)), traj, ticks, t_end=9, c_col=2.0, payment=5.0)
    how = {(a["uav"], a["task"]): a["how"] for a in attempts(res)}
    assert how == {("uav_0", "t0"): "delivered", ("uav_1", "t1"): "delivery_failed", ("uav_2", "t1"): "delivered",
                   ("uav_3", "t2"): "dropout", ("uav_4", "t4"): "timeout", ("uav_5", "t5"): "crashed",
                   ("uav_6", "t6"): "out_of_energy", ("uav_7", "t7"): "timeout"}
    c = episode_causes(res, t_max=20, lambda_col=1.0, lambda_pay=0.1)
    assert (c["n_tasks"], c["delivered"], c["redispatched_delivered"]) == (8, 2, 1)
    assert {k: c[k] for k in LOSSES} == {"lost_unassigned": 1, "lost_dropout": 1, "lost_failed_delivery": 0,
                                         "lost_timeout": 2, "lost_collision": 1, "lost_energy": 1}
    assert (c["U_col"], c["U_pay"]) == (2.0, pytest.approx(0.5))
    # t0: moves at ticks 0 and 2 of its 3 held ticks; t1: uav_1 held 0-2 without a move, uav_2
    # held 3-7 moving at 3, 4, 5, unheld 2-3; the six undelivered tasks: held or not until the
    # end (9), then 20 - 9 each
    assert c["reach_route"] == pytest.approx((2 + 3) / 8)
    assert c["reach_stall"] == pytest.approx((1 + 2 + 1 + 6 + 9 + 4 + 5 + 6) / 8)
    assert c["reach_unheld"] == pytest.approx((1 + 3 + 9 + 5 + 4 + 3) / 8)
    assert c["reach_tail"] == pytest.approx(6 * 11 / 8)
    reach = (3 + 7 + 6 * 20) / 8   # delivered at 3 and 7, the others count T_max
    assert sum(c[p] for p in ("reach_route", "reach_stall", "reach_unheld", "reach_tail")) == pytest.approx(reach)


def test_an_episode_without_tasks_is_refused():
    with pytest.raises(ValueError, match="res.tasks"):
        episode_causes(result([], (), [], [], 0), 10, 1.0, 0.1)


def _row(res, method, cfg):
    return episode_row(res, Cell(method, 0.0, 0.0), cfg)


def test_dropout_redispatch_in_a_flown_episode_adds_up():
    fixed = corridor(starts=((0, 0), (0, 2)), goal=(7, 0), size=8)
    spec = sample_episode(fixed, 0, 0)
    holder = next(e["uav"] for e in run_specs([spec], "proposed", POLICY)[0].events if e["kind"] == "assign")
    spec.dropout_tick[:] = NEVER
    spec.dropout_tick[int(holder.split("_")[1])] = 2
    res = run_specs([spec], "proposed", POLICY)[0]
    row = _row(res, "proposed", fixed.config)
    assert (row["delivered"], row["redispatched_delivered"], row["lost_dropout"]) == (1, 1, 0)
    assert row["reach_tail"] == 0.0 and row["reach_route"] >= 7   # 7 cells from either start
    assert row["reach_stall"] > 0   # the silent holder still held the task until it was detected
    for metric in PARTS:
        assert recompose(row, metric) == pytest.approx(row[metric], abs=1e-9)


@pytest.mark.parametrize("method", ["proposed", "centralized_ppo"])
def test_failed_deliveries_and_the_other_causes_in_flown_episodes(method):
    fixed = corridor(starts=((0, 0), (0, 2)), goal=(7, 0), size=8, unreliable_ratio=1.0,
                     unreliable_action_noise=0.0, unreliable_delivery_failure=1.0)
    row = _row(run_episode(fixed, 0, 0, method, POLICY), method, fixed.config)
    assert row["lost_failed_delivery"] == 1 and row["delivered"] == 0 and row["reach_tail"] > 0
    short = corridor(starts=((0, 0),), goal=(7, 0), size=8, t_max=4)   # 7 moves needed, 4 ticks
    row = _row(run_episode(short, 0, 0, method, POLICY), method, short.config)
    assert row["lost_timeout"] == 1 and row["reach_route"] == 4.0
    heavy = FixedMap(fixed.config, fixed.grid, fixed.starts, (Task(0, (7, 0), 0.5, 50.0, 100, 2.0),),
                     fixed.uavs, "heavy")   # no UAV carries 50
    row = _row(run_episode(heavy, 0, 0, method, POLICY), method, heavy.config)
    assert row["lost_unassigned"] == 1 and row["reach_route"] == row["reach_stall"] == 0.0
    for metric in PARTS:
        assert recompose(row, metric) == pytest.approx(row[metric], abs=1e-9)
    assert set(CAUSE_FIELDS) <= set(row)

"""Energy-safe dispatch (issue 29): Eq. (13) over the whole trip, handbacks, the bounded pool view."""
import math

import numpy as np
import pytest

from edge_orchestrator.core.energy import BOUND, SLACK, EnergyRule, least_cost
from edge_orchestrator.core.task_pool import RECENT, TaskState
from edge_orchestrator.core.validation import Rejected

from orchestrator_helpers import build


def _wall(g=8):
    """A wall at x = 3 with one gap at y = 7."""
    blocked = np.zeros((g, g), dtype=bool)
    blocked[3, :7] = True
    return blocked


def test_least_cost_goes_round_walls_and_counts_diagonals_as_the_world_drains():
    free = ~_wall()
    c = least_cost(free, [(0, 0)])
    assert c[0, 0] == 0 and c[0, 5] == 5 and c[2, 2] == pytest.approx(2 * math.sqrt(2))
    # to (4, 0) behind the wall: up through the gap at (3, 7) and down again
    assert c[4, 0] == pytest.approx(least_cost(free, [(4, 0)])[0, 0])
    assert c[4, 0] == pytest.approx(10 + 4 * math.sqrt(2))   # via the gap (3, 7), not 4 across
    assert least_cost(np.ones((4, 4), bool), [(0, 0)], 4)[3, 3] == 6   # A4: no diagonals
    boxed = np.ones((5, 5), dtype=bool)
    boxed[1:4, 2] = False   # a wall cutting the grid in two (A4 and A8 alike)
    boxed[0, 2] = boxed[4, 2] = False
    assert np.isinf(least_cost(boxed, [(0, 0)])[0, 4])


def test_the_way_home_is_a_shortest_path_round_the_wall_and_ends_at_the_point():
    rule = EnergyRule(_wall(), [(0, 0)], 0.15)
    start = (5, 0)   # behind the wall from the point: the way goes up through the gap (3, 7)
    cells, here = [start], start
    while here != (0, 0):
        here = rule.way_home(here, (0, 0), 1)
        assert not _wall()[here] and max(abs(here[0] - cells[-1][0]), abs(here[1] - cells[-1][1])) == 1
        cells.append(here)
        assert len(cells) < 64
    cost = sum(math.dist(a, b) for a, b in zip(cells, cells[1:]))
    assert cost == pytest.approx(rule.home[start])   # no cheaper way exists
    assert (3, 7) in cells
    assert rule.way_home(start, (0, 0), 3) == cells[3]   # lookahead: 3 moves along the same way
    assert rule.way_home((1, 1), (0, 0), 5) == (0, 0)    # nearer than the lookahead: the point
    boxed = np.zeros((5, 5), dtype=bool)
    boxed[:, 2] = True
    cut = EnergyRule(boxed, [(0, 0)], 0.15)
    assert cut.way_home((0, 4), (0, 0), 2) == (0, 0)     # no path: straight at the point


def test_the_bound_is_never_below_the_planners_route():
    """GA_ACO's routes on maps other than the tuning seeds' cost at most BOUND x least + SLACK/2
    per leg (energy.py's module doc)."""
    from planner_node.core.plan import plan_route
    from sim_world.core.scenario import sample_episode
    from sim_world.core.scenario_io import default_scenario
    from uav_crowd_eval.operations import OPS_DEFAULTS

    sc = default_scenario().replace(**OPS_DEFAULTS, n_uavs=4)
    checked = 0
    for seed in (1_000_050, 1_000_051, 1_000_052):
        spec = sample_episode(sc, seed, 0)
        free = ~spec.grid.blocked()
        cells = np.argwhere(free)
        rng = np.random.default_rng(seed)
        for _ in range(25):
            a, b = (tuple(int(v) for v in c) for c in cells[rng.choice(len(cells), 2, replace=False)])
            res = plan_route(spec.grid, a, b, "GA_ACO", time_budget_s=5.0, seed=int(rng.integers(1 << 30)))
            assert res.success, res.message
            p = [tuple(c) for c in res.path]
            cost = sum(math.dist(u, v) for u, v in zip(p, p[1:]))
            assert cost <= BOUND * least_cost(free, [b])[a] + SLACK / 2 + 1e-9, (seed, a, b)
            checked += 1
    assert checked == 75


def _ops(orch, reserve=0.15, blocked=None):
    rule = EnergyRule(np.zeros((16, 16), bool) if blocked is None else blocked, [(0, 0)], reserve)
    orch.use_energy(rule)
    return rule


def test_dispatch_counts_the_way_back_to_recharge_and_the_reserve():
    orch, parts = build(1)
    rule = _ops(orch)
    assert orch.config.dispatch.b_min == 0.15
    # uav0 at (0, 0) with 200 units: to (10, 0) and back is 20 units, bounded 27 = 0.135
    orch.report_status(parts["uav0"].status((0, 0), 0.28, 0.0), 1.0)
    orch.submit_task("t0", (10, 0), 0.5, 0.0, 100, 1.0, 1.0)
    assert orch.dispatch_round(1.0) == []   # 0.28 - 0.135 < 0.15
    orch.report_status(parts["uav0"].status((0, 0), 0.29, 0.0), 2.0)
    assert [a.task_id for a in orch.dispatch_round(2.0)] == ["t0"]   # 0.29 - 0.135 >= 0.15
    assert rule.dispatch_need([(0, 0)], [(10, 0)], [200.0])[0, 0] == pytest.approx((BOUND * 20 + SLACK) / 200)
    # the goal alone (the paper's energy term) would have sent it at 0.28 already
    plain, p2 = build(1)
    plain.report_status(p2["uav0"].status((0, 0), 0.28, 0.0), 1.0)
    plain.submit_task("t0", (10, 0), 0.5, 0.0, 100, 1.0, 1.0)
    assert len(plain.dispatch_round(1.0)) == 1


def test_a_handback_reopens_the_task_unsettled_and_for_others_only():
    orch, parts = build(2)
    _ops(orch)
    orch.submit_task("t0", (10, 0), 0.5, 0.0, 100, 1.0, 0.0)
    (a,) = [x for x in orch.dispatch_round(1.0) if x.task_id == "t0"]
    other = "uav1" if a.uav_id == "uav0" else "uav0"
    rep0 = orch.registry.uavs[a.uav_id].status.rep
    # the rule says it owes a handback: far from home with little left
    # from (8, 0): 2 to the goal, 10 home = 0.06 of 200 units
    assert orch.owes_handback(a.uav_id, (8, 0), 0.2) and not orch.owes_handback(a.uav_id, (8, 0), 0.22)
    assert not orch.owes_handback(other, (8, 0), 0.2)   # holds nothing
    p = parts[a.uav_id]
    bad = p.sign({"kind": "outcome", "task_id": "t0", "success": True, "collision": False, "handback": True})
    with pytest.raises(Rejected) as err:
        orch.report_outcome(bad, 2.0)
    assert err.value.field == "handback"
    ok = p.sign({"kind": "outcome", "task_id": "t0", "success": False, "collision": False, "handback": True})
    assert orch.report_outcome(ok, 2.0) is None
    task = orch.pool.tasks["t0"]
    assert task.state is TaskState.REASSIGNED and task.reassign_count == 0 and task.excluded == {a.uav_id}
    rec = orch.registry.uavs[a.uav_id]
    assert rec.task_id is None and rec.status.rep == rep0 and rec.outcomes == 0
    assert orch.handbacks == 1 and orch.settlements == []
    orch.report_status(parts[other].status((0, 0), 1.0, 0.0), 3.0)
    orch.report_status(p.status((0, 0), 1.0, 0.0), 3.0)
    assert [(x.uav_id, x.task_id) for x in orch.dispatch_round(3.0)] == [(other, "t0")]


def test_the_task_pool_view_is_the_unfinished_tasks_and_the_recent_finished_ones():
    orch, parts = build(1, max_tasks=10_000)
    for k in range(300):
        orch.submit_task(f"t{k:03d}", (1, 1), 0.5, 0.0, 5, 1.0, float(k))
        orch.dispatch_round(float(k))   # each expires 5 ticks on; the one UAV holds one
    view = orch.pool.view()
    assert len(orch.pool.tasks) == 300 and len(view) <= RECENT + 6
    assert {t.task_id for t in view} >= {t.task_id for t in orch.pool.tasks.values()
                                         if t.state not in (TaskState.EXPIRED, TaskState.COMPLETED)}
    assert [t.task_id for t in view] == sorted(t.task_id for t in view)


@pytest.mark.parametrize("reserve", [-0.1, 1.0, math.nan])
def test_a_reserve_outside_0_1_is_refused_naming_it(reserve):
    with pytest.raises(ValueError, match="reserve"):
        EnergyRule(np.zeros((4, 4), bool), [(0, 0)], reserve)


def test_an_operations_pool_lets_finished_tasks_go_and_its_metrics_stay_the_same():
    from edge_orchestrator.core.ops_metrics import facade_ops_metrics

    def run(keep):
        orch, parts = build(2, max_tasks=10_000)
        orch.pool.keep_finished = keep
        for k in range(400):
            orch.submit_task(f"t{k:03d}", (1 + k % 5, 1), 0.5, 0.0, 6, 1.0, float(k))
            for a in orch.dispatch_round(float(k)):
                if k % 3:   # some delivered, the rest expire
                    orch.report_outcome(parts[a.uav_id].outcome(a.task_id, success=True), k + 0.5)
        held = len(orch.pool.tasks)
        report = orch.end_episode(400.0)
        return held, report.metrics, facade_ops_metrics(orch, 400.0)

    (kept, m_all, ops_all), (held, m_let, ops_let) = run(True), run(False)
    assert kept == 400 and held <= RECENT + 8
    assert ops_let == ops_all and m_let == m_all
    assert ops_all.delivered > 0 and ops_all.missed > 0

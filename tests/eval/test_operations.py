"""Operations mode (issue 13 item 5): the task stream, the depot, per-task settlement, metrics."""
import numpy as np
import pytest

from edge_orchestrator.core.ops_metrics import WINDOWS, mean_ops, ops_metrics
from edge_orchestrator.core.settlement import Settlement
from edge_orchestrator.core.task_pool import TaskPool, TaskState
from sim_world.core.config import ConfigError, ScenarioConfig
from sim_world.core.lockstep import WorldStepper
from sim_world.core.operations import Depot, arrival_of, arriving
from sim_world.core.scenario import sample_episode
from uav_crowd_eval.operations import main, operations_scenario, run_operations

BASE = ScenarioConfig(n_uavs=4, region_radius=4.0, unreliable_ratio=0.25)


def ops(rate=0.05, duration=150, **kw):
    return operations_scenario(BASE, rate, duration, **kw)


def test_stream_is_seeded_poisson_with_deadlines_from_arrival():
    sc = ops(rate=0.3, duration=4000)
    a, b = sample_episode(sc, 7, 0), sample_episode(sc, 7, 0)
    assert a.tasks == b.tasks and arrival_of(a) == arrival_of(b)
    assert sample_episode(sc, 8, 0).tasks != a.tasks
    arr = np.array(arrival_of(a))
    assert np.all(np.diff(arr) >= 0) and arr.min() >= 0 and arr.max() < 4000
    # Poisson(0.3) over 4000 ticks: 1200 expected, sd ~35
    assert abs(len(arr) - 1200) < 5 * np.sqrt(1200)
    counts = np.bincount(arr, minlength=4000)
    assert abs(counts.var() / counts.mean() - 1.0) < 0.15    # Poisson: variance = mean
    lo, hi = sc.tasks.deadline
    rel = np.array([t.deadline for t in a.tasks]) - arr
    assert rel.min() >= lo and rel.max() <= hi
    assert [t.task_id for t in arriving(a, int(arr[0]))][0] == 0
    assert a.config.t_max == 4000 and a.depot is not None


def test_no_stream_at_rate_zero_and_plain_episodes_unchanged():
    assert sample_episode(ops(rate=0.0), 3, 0).tasks == ()
    plain = sample_episode(BASE, 3, 0)
    assert "operations" not in BASE.to_dict() and "arrivals" not in plain.extra
    assert arriving(plain, 0) == list(plain.tasks) and arriving(plain, 1) == []


@pytest.mark.parametrize("change, field", [
    (dict(rate=-0.1), "operations.rate"), (dict(duration=0), "operations.duration"),
    (dict(duration=-5), "operations.duration"), (dict(recharge_rate=0.0), "operations.recharge_rate"),
    (dict(rate=float("nan")), "operations.rate"), (dict(reserve=1.0), "operations.reserve"),
    (dict(reserve=-0.01), "operations.reserve"), (dict(recharge_points=[[3, 99]]), "operations.recharge_points[0]"),
    (dict(recharge_points=[[3]]), "operations.recharge_points[0]")])
def test_bad_operations_values_name_their_field(change, field):
    kw = dict(rate=0.05, duration=100) | change
    with pytest.raises(ConfigError) as err:
        operations_scenario(BASE, **kw)
    assert err.value.field == field and str(err.value).startswith(field + ":")
    assert "\n" not in str(err.value)


def test_zero_uavs_and_random_starts_are_refused_by_name():
    with pytest.raises(ConfigError, match="^n_uavs:"):
        operations_scenario(BASE.replace(n_uavs=4), 0.05, 100).replace(n_uavs=0)
    with pytest.raises(ConfigError, match="^start_mode:"):
        operations_scenario(BASE.replace(start_mode="random"), 0.05, 100)


def test_cli_bad_input_is_one_line_naming_the_field(capsys):
    assert main(["--rate", "-1", "--duration", "50", "--rule", "nearest"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: operations.rate:") and "\n" not in err
    assert main(["--rate", "0.1", "--duration", "0", "--rule", "nearest"]) == 2
    assert capsys.readouterr().err.startswith("error: operations.duration:")
    assert main(["--uavs", "0", "--duration", "50", "--rule", "nearest"]) == 2
    assert capsys.readouterr().err.startswith("error: n_uavs:")


def test_recharge_points_the_depot_cannot_reach_are_refused_by_name():
    spec = sample_episode(ops(), 2, 0)
    wall = next(tuple(int(v) for v in c) for c in np.argwhere(spec.grid.blocked()))
    with pytest.raises(ConfigError) as err:
        sample_episode(ops(recharge_points=[list(wall)]), 2, 0)
    assert err.value.field == "operations.recharge_points" and str(list(wall)) in str(err.value)
    free = next(tuple(int(v) for v in c) for c in np.argwhere(~spec.grid.blocked()) if tuple(c) != spec.depot)
    more = sample_episode(ops(recharge_points=[list(free)]), 2, 0)
    assert Depot.of(more).points == (tuple(spec.depot), free) and Depot.of(more).home(free)


def test_depot_recharges_only_idle_uavs_at_home():
    spec = sample_episode(ops(recharge_rate=0.1), 2, 0)
    st = WorldStepper(spec)
    depot = Depot.of(spec)
    home = [i for i, c in enumerate(spec.starts.tolist()) if depot.home(c)]
    assert home
    st.world.energy[0, :] = 0.5
    away = next(i for i in range(spec.n_uavs) if i not in home) if len(home) < spec.n_uavs else None
    st.step({})   # nobody flies
    for i in home:
        assert st.world.energy[0, i] == pytest.approx(0.6)
    if away is not None:
        assert st.world.energy[0, away] == pytest.approx(0.5)
    for _ in range(10):
        st.step({})
    assert st.world.energy[0, home[0]] == pytest.approx(1.0)   # capped at a full battery


def _pool_with_history():
    pool = TaskPool(16)
    for j, (t0, deadline) in enumerate([(0, 50), (10, 20), (20, 200), (5, 10)]):
        pool.submit(f"task{j}", (1, 1), 0.5, 1.0, deadline, 1.0, float(t0))
    t = pool.tasks
    pool.transition(t["task0"], TaskState.ASSIGNED, 2.0, "uav_0", "dispatch")
    pool.transition(t["task0"], TaskState.IN_PROGRESS, 3.0, "uav_0", "status")
    pool.transition(t["task0"], TaskState.COMPLETED, 12.0, "uav_0", "delivered")     # latency 12
    pool.transition(t["task1"], TaskState.ASSIGNED, 10.0, "uav_1", "dispatch")
    pool.transition(t["task1"], TaskState.EXPIRED, 30.0, "uav_1", "deadline passed")  # missed
    pool.transition(t["task2"], TaskState.ASSIGNED, 90.0, "uav_0", "dispatch")       # open at the end
    return pool


def test_ops_metrics_from_the_pool_and_settlements():
    pool = _pool_with_history()
    # task3 (due 15) never assigned, expired at 15; task2 held from 90 and not due at 100: censored
    pool.transition(pool.tasks["task3"], TaskState.EXPIRED, 15.0, None, "deadline passed")
    sett = [Settlement("uav_0", "task0", 12.0, True, False, False, 5, 0.1, 1.0, 0.9, 3.0),
            Settlement("uav_1", "task1", 30.0, False, False, False, 5, 0.1, 0.0, 0.5, 1.0),
            Settlement("uav_0", "task9", 95.0, True, False, False, 5, 0.1, 1.0, 0.9, 2.0)]
    m = ops_metrics(list(pool.tasks.values()), sett, ["uav_1", "uav_0", "uav_2"], 100)
    assert (m.arrived, m.delivered, m.missed) == (4, 1, 2)
    assert m.delivered_per_1000_ticks == pytest.approx(10.0)
    assert m.deadline_miss_rate == pytest.approx(2 / 3)
    assert m.latency_p50_ticks == m.latency_p95_ticks == pytest.approx(12.0)
    # held: task0 2..12, task1 10..30, task2 90..100 = 40 UAV-ticks of 3 x 100
    assert m.utilisation == pytest.approx(40 / 300)
    assert len(m.payments_over_time) == WINDOWS and m.window_ends[-1] == 100
    assert m.payments_over_time[0] == 0.0 and m.payments_over_time[1] == pytest.approx(3.0)
    assert m.payments_over_time[2] == pytest.approx(4.0) and m.payments_total == pytest.approx(6.0)
    # final: uav_0 5, uav_1 1, uav_2 0 -> Eq. (6) (|5-1|+|5-0|+|1-0|) * 2 / (2 * 3 * 6)
    assert m.gini == pytest.approx(20 / 36) and m.gini_over_time[-1] == m.gini


def test_an_operations_run_streams_tasks_settles_them_and_is_reproducible():
    sc = ops(rate=0.06, duration=160)
    spec = sample_episode(sc, 11, 0)
    res = run_operations(sc, [11], "nearest")[0]
    assert res.t_end == 160 and res.ops is not None and res.ops.ticks == 160
    arrival = {f"task{t.task_id}": a for t, a in zip(spec.tasks, arrival_of(spec))}
    assigns = [e for e in res.events if e["kind"] == "assign"]
    assert assigns and all(e["t"] >= arrival[e["task"]] for e in assigns)
    assert any(arrival[e["task"]] > 0 for e in assigns)      # tasks came during the run
    assert res.ops.arrived == len(spec.tasks) and res.ops.delivered >= 1
    assert res.ops.payments_total == pytest.approx(sum(res.payments.values()))
    again = run_operations(sc, [11], "nearest")[0]
    assert again.ops.to_dict() == res.ops.to_dict()
    # the UAVs fly home: each one that flew a task and ended its last 10+ ticks before the end
    # is at the depot
    depot = Depot.of(spec)
    last = {}
    for e in res.events:
        if e["uav"] is not None and e["kind"] in ("assign", "delivered", "delivery_failed"):
            last[e["uav"]] = (e["t"], e["kind"])
    idle = [int(u.split("_")[1]) for u, (t, kind) in last.items() if kind != "assign" and t < 150]
    assert idle and all(depot.home(res.trajectories[i][-1].tolist()) for i in idle)


def test_mean_ops_averages_figures_and_sums_counts():
    pool = _pool_with_history()
    pool.transition(pool.tasks["task3"], TaskState.EXPIRED, 15.0, None, "deadline passed")
    a = ops_metrics(list(pool.tasks.values()), [], ["uav_0"], 100)
    b = ops_metrics([], [], ["uav_0"], 50)
    m = mean_ops([a, b])
    assert m["delivered_per_1000_ticks"] == pytest.approx((10.0 + 0.0) / 2)
    assert m["latency_p95_ticks"] == a.latency_p95_ticks and b.latency_p95_ticks is None
    assert m["deadline_miss_rate"] == a.deadline_miss_rate and b.deadline_miss_rate is None
    assert (m["delivered"], m["arrived"]) == (1, 4) and len(m["gini_over_time"]) == WINDOWS

"""The planner node in this process: PlanRoute on a published map, bad requests, the
time-budget cap, and concurrent requests (a long plan does not hold up a short one)."""
from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest
import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter

import planner_node.workers as workers_module
from planner_node.core.ga import GAParams
from planner_node.node import PlannerNode
from sim_world.conversions import grid_map_to_msg
from sim_world.core.grid_map import GridMap
from uav_crowd_common import names, qos
from uav_crowd_msgs.msg import Cell, GridMap as GridMapMsg
from uav_crowd_msgs.srv import PlanRoute

R = PlanRoute.Request
ALGOS = {"GA": R.ALGO_GA, "ACO": R.ALGO_ACO, "GA_ACO": R.ALGO_GA_ACO, "ASTAR": R.ALGO_ASTAR}
START, GOAL, WALLED_IN = (2, 2), (13, 2), (14, 14)


def _map(version: int = 7, size: int = 16) -> GridMap:
    """A wall at x=8 (y <= 12) to go around, and WALLED_IN closed off on all 8 sides."""
    obs = np.zeros((size, size), dtype=bool)
    obs[8, 0:13] = True
    wx, wy = WALLED_IN
    obs[wx - 1:wx + 2, wy - 1:wy + 2] = True
    obs[wx, wy] = False
    return GridMap(size=size, obstacles=obs, region_center=GOAL, version=version)


def _request(algo="ASTAR", start=START, goal=GOAL, version=7, budget=1.0, **weights):
    return R(map_version=version, start=Cell(x=start[0], y=start[1]),
             goal=Cell(x=goal[0], y=goal[1]), algorithm=ALGOS.get(algo, algo),
             time_budget_s=budget, seed=3, **weights)


@pytest.fixture
def rig(ros_context):
    """(executor, probe node, start_planner(**kwargs) -> PlannerNode, client)."""
    executor = MultiThreadedExecutor(num_threads=4, context=ros_context)
    probe = rclpy.create_node("planner_probe", context=ros_context)
    executor.add_node(probe)
    client = probe.create_client(PlanRoute, names.SRV_PLAN_ROUTE, qos_profile=qos.SERVICE)
    started = []

    def start_planner(**kwargs):
        node = PlannerNode(context=ros_context, **kwargs)
        executor.add_node(node)
        started.append(node)
        return node

    yield executor, probe, start_planner, client
    for node in [*started, probe]:
        executor.remove_node(node)
        node.destroy_node()
    executor.shutdown()


def _call(executor, spin_until, client, req, timeout_s=10.0):
    assert spin_until(executor, client.service_is_ready, timeout_s=10.0), "service not up"
    future = client.call_async(req)
    assert spin_until(executor, future.done, timeout_s=timeout_s), "no answer in time"
    return future.result()


def _publish_map(probe, grid_map):
    pub = probe.create_publisher(GridMapMsg, names.WORLD_MAP, qos.MAP)
    pub.publish(grid_map_to_msg(grid_map, action_set=8))
    return pub


def _check_route(res, grid_map, start, goal):
    path = [(c.x, c.y) for c in res.waypoints]
    assert path[0] == start and path[-1] == goal
    assert all(max(abs(a - c), abs(b - d)) == 1 for (a, b), (c, d) in zip(path, path[1:]))
    assert not any(grid_map.obstacles[x, y] for x, y in path)
    assert res.length == len(path) - 1 and math.isfinite(res.cost_j) and res.cost_j > 0


def test_every_algorithm_answered_and_other_map_versions_refused(rig, spin_until):
    executor, probe, start_planner, client = rig
    gm = _map(version=7)
    _pub = _publish_map(probe, gm)  # before the planner exists: transient local must carry it
    planner = start_planner()
    assert spin_until(executor, lambda: planner._map is not None, timeout_s=10.0)

    best = _call(executor, spin_until, client, _request("ASTAR"))
    assert best.success and best.proven_optimal, best.message
    _check_route(best, gm, START, GOAL)
    for algo in ("GA", "ACO", "GA_ACO"):
        res = _call(executor, spin_until, client, _request(algo))
        assert res.success, f"{algo}: {res.message}"
        _check_route(res, gm, START, GOAL)
        assert res.cost_j >= best.cost_j - 1e-9 and res.iterations > 0 and res.time_s > 0
        parts = res.length + res.near_obstacle + res.zone_violations + res.energy
        assert parts > 0

    stale = _call(executor, spin_until, client, _request("GA_ACO", version=6))
    assert not stale.success and not stale.waypoints
    assert "version 6" in stale.message and "version 7" in stale.message

    _pub8 = _publish_map(probe, _map(version=8))
    assert spin_until(executor, lambda: planner._map.version == 8, timeout_s=10.0)
    old = _call(executor, spin_until, client, _request("ASTAR", version=7))
    assert not old.success and "version 7" in old.message and "version 8" in old.message
    assert _call(executor, spin_until, client, _request("ASTAR", version=8)).success


def test_a_request_for_a_map_not_here_yet_waits_for_it(rig, spin_until):
    """The agent asks once its own copy of a new map has come; the planner's may come later
    (the two travel apart). The request waits up to map_wait_s for it, and is then refused."""
    executor, probe, start_planner, client = rig
    _pub7 = _publish_map(probe, _map(version=7))
    planner = start_planner(parameter_overrides=[Parameter("map_wait_s", value=10.0)])
    assert spin_until(executor, lambda: planner._map is not None and client.service_is_ready(), timeout_s=10.0)
    future = client.call_async(_request("ASTAR", version=8))
    assert spin_until(executor, lambda: bool(planner._map_waits), timeout_s=10.0)
    spin_until(executor, future.done, timeout_s=0.3)
    assert not future.done()
    _pub8 = _publish_map(probe, _map(version=8))
    assert spin_until(executor, future.done, timeout_s=10.0)
    assert future.result().success, future.result().message
    assert not planner._map_waits and planner._wait_timer.is_canceled()

    planner.set_parameters([Parameter("map_wait_s", Parameter.Type.DOUBLE, 0.3)])
    t0 = time.monotonic()
    never = _call(executor, spin_until, client, _request("ASTAR", version=9))
    assert time.monotonic() - t0 >= 0.3
    assert not never.success and "version 9" in never.message and "version 8" in never.message
    assert not planner._map_waits


BAD_REQUESTS = [  # (request keyword arguments, words the message must hold)
    (dict(start=(-1, 2)), ("start", "off")),
    (dict(start=(16, 2)), ("start", "off")),
    (dict(goal=(3, 99)), ("goal", "off")),
    (dict(start=(8, 3)), ("start", "obstacle")),
    (dict(goal=(8, 0)), ("goal", "obstacle")),
    (dict(goal=WALLED_IN), ("no route",)),
    (dict(algo="ASTAR", goal=WALLED_IN), ("no route",)),
    (dict(algo=9), ("unknown algorithm", "9")),
    (dict(budget=0.0), ("time_budget_s",)),
    (dict(budget=-1.0), ("time_budget_s",)),
    (dict(budget=float("nan")), ("time_budget_s",)),
    (dict(budget=-float("inf")), ("time_budget_s",)),
    (dict(lambda_l=1.0, lambda_o=-0.5), ("lambda_o",)),
    (dict(lambda_l=1.0, lambda_e=float("nan")), ("lambda_e",)),
    (dict(lambda_z=float("nan")), ("lambda_z",)),
    (dict(lambda_l=float("inf")), ("lambda_l",)),
]


def test_bad_requests_answered_with_a_reason_and_the_node_stays_up(rig, spin_until):
    executor, probe, start_planner, client = rig
    planner = start_planner()
    no_map = _call(executor, spin_until, client, _request("GA_ACO"))
    assert not no_map.success and "no map" in no_map.message and names.WORLD_MAP in no_map.message

    gm = _map(version=7)
    _pub = _publish_map(probe, gm)
    assert spin_until(executor, lambda: planner._map is not None, timeout_s=10.0)
    good = _request("GA_ACO", budget=0.5)
    for kwargs, words in BAD_REQUESTS:
        kwargs = dict(kwargs)
        res = _call(executor, spin_until, client, _request(kwargs.pop("algo", "GA_ACO"), **kwargs))
        assert not res.success and not res.waypoints, f"{kwargs}: {res.message}"
        assert all(w in res.message for w in words), f"{kwargs}: {res.message!r} lacks {words}"
        after = _call(executor, spin_until, client, good)
        assert after.success, f"after {kwargs}: {after.message}"
        _check_route(after, gm, START, GOAL)
    assert planner.requests_served == 1 + 2 * len(BAD_REQUESTS)


IN_NODE = Parameter("workers", value=0)


@pytest.fixture
def long_ga(monkeypatch):
    """GA that never converges early, so it runs to its time budget; records when it starts.
    For a planner that plans in its own process (IN_NODE): a worker process would not see the patch."""
    started = threading.Event()

    def plan_route(*args, algorithm, **kwargs):
        if algorithm == "GA":
            kwargs["ga_params"] = GAParams(max_generations=10**9, patience=10**9)
            started.set()
        return real(*args, algorithm=algorithm, **kwargs)

    real = workers_module.plan_route
    monkeypatch.setattr(workers_module, "plan_route", plan_route)
    return started


def test_time_budget_capped_by_the_max_time_budget_s_parameter(rig, spin_until, long_ga):
    executor, probe, start_planner, client = rig
    planner = start_planner(parameter_overrides=[Parameter("max_time_budget_s", value=0.2), IN_NODE])
    _pub = _publish_map(probe, _map(version=7))
    assert spin_until(executor, lambda: planner._map is not None, timeout_s=10.0)
    for budget in (30.0, float("inf")):
        t0 = time.monotonic()
        res = _call(executor, spin_until, client, _request("GA", budget=budget))
        assert res.success and "budget ran out" in res.message, res.message
        assert 0.15 <= res.time_s <= 0.5 and time.monotonic() - t0 < 2.0, res.time_s
    # a later change of the parameter applies to the next request
    assert planner.set_parameters([Parameter("max_time_budget_s", value=0.6)])[0].successful
    res = _call(executor, spin_until, client, _request("GA", budget=30.0))
    assert res.success and 0.5 <= res.time_s <= 0.9, res.time_s


def test_a_long_plan_does_not_hold_up_a_short_one(rig, spin_until, long_ga):
    executor, probe, start_planner, client = rig
    planner = start_planner(parameter_overrides=[IN_NODE])
    size = 64
    obs = np.zeros((size, size), dtype=bool)
    obs[32, 4:60] = True
    gm = GridMap(size=size, obstacles=obs, version=3)
    _pub = _publish_map(probe, gm)
    assert spin_until(executor, lambda: planner._map is not None, timeout_s=10.0)
    assert spin_until(executor, client.service_is_ready, timeout_s=10.0)

    slow = client.call_async(_request("GA", (2, 30), (60, 30), version=3, budget=1.5))
    assert spin_until(executor, long_ga.is_set, timeout_s=10.0), "GA never started"
    fast = client.call_async(_request("ASTAR", (2, 30), (60, 30), version=3))
    assert spin_until(executor, fast.done, timeout_s=10.0)
    assert not slow.done(), "the short A* request waited for the long GA plan"
    assert spin_until(executor, slow.done, timeout_s=10.0)
    ga, astar = slow.result(), fast.result()
    assert astar.success and astar.proven_optimal and ga.success, (astar.message, ga.message)
    # the GA kept its budget; A*'s own time is not asserted (it shares the GIL with the GA,
    # and how long that takes on a loaded machine is a benchmark's question, not this test's)
    assert 1.2 <= ga.time_s <= 1.8 and astar.time_s < ga.time_s, (ga.time_s, astar.time_s)
    assert ga.cost_j >= astar.cost_j - 1e-9


def test_a_burst_of_requests_is_answered_in_full(rig, spin_until):
    executor, probe, start_planner, client = rig
    planner = start_planner()
    _pub = _publish_map(probe, _map(version=7))
    assert spin_until(executor, lambda: planner._map is not None, timeout_s=10.0)
    assert spin_until(executor, client.service_is_ready, timeout_s=10.0)
    futures = [client.call_async(_request("GA_ACO", budget=0.05)) for _ in range(40)]
    assert spin_until(executor, lambda: all(f.done() for f in futures), timeout_s=60.0), \
        f"{sum(not f.done() for f in futures)} of {len(futures)} requests never answered"
    assert all(f.result().success for f in futures)


def test_a_worker_plans_the_route_the_node_would_and_a_dead_worker_is_replaced():
    from planner_node.core.plan import plan_route
    from planner_node.workers import PlanWorkers

    obs = np.zeros((12, 12), dtype=bool)
    obs[6, 1:11] = True
    gm = GridMap(size=12, obstacles=obs, version=1)
    said = []
    workers = PlanWorkers(1, said.append)
    try:
        for algorithm in ("GA_ACO", "ASTAR"):
            here = plan_route(gm, (0, 0), (11, 11), algorithm=algorithm, seed=4, time_budget_s=30.0)
            there = workers.plan(gm, (0, 0), (11, 11), algorithm=algorithm, seed=4, time_budget_s=30.0)
            assert there.success and there.path == here.path and there.cost == here.cost
        for process in list(workers._pool._processes.values()):
            process.kill()
            process.join()
        again = workers.plan(gm, (0, 0), (11, 11), algorithm="ASTAR", seed=4)
        assert again.success and said and "worker died" in said[0]
        assert workers.plan(gm, (0, 0), (11, 11), algorithm="ASTAR", seed=4).path == again.path
    finally:
        workers.close()


def test_the_workers_exit_when_the_node_process_is_killed(tmp_path):
    """A worker holds both ends of its call queue: without its watch it would outlive a
    planner killed (or crashed) for ever."""
    import os
    import signal
    import subprocess
    import sys

    from launched import alive

    script = tmp_path / "planner_process.py"
    script.write_text("from planner_node.workers import PlanWorkers\n"
                      "import time\n"
                      "if __name__ == '__main__':\n"
                      "    w = PlanWorkers(2)\n"
                      "    print(*w._pool._processes, flush=True)\n"
                      "    time.sleep(60)\n")
    node = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        pids = [int(p) for p in node.stdout.readline().split()]
        assert len(pids) == 2 and all(alive(p) for p in pids), pids
        node.send_signal(signal.SIGKILL)
        node.wait(10)
        deadline = time.monotonic() + 10.0
        while any(alive(p) for p in pids) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(alive(p) for p in pids), "a worker outlived the node"
    finally:
        node.kill()
        for p in pids if "pids" in locals() else []:
            try:
                os.kill(p, signal.SIGKILL)
            except ProcessLookupError:
                pass

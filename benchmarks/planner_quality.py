"""Planner quality benchmark: J of GA, ACO and GA_ACO relative to A*'s optimum, and
planning time relative to A*, on seeded random maps (and optional scenario maps).

    python benchmarks/planner_quality.py [--n16 200] [--n32 100] [--scenario FOLDER]
                                         [--skip-service] [--clients 20] [--requests 25]
                                         [--seed EVALUATION] [--out FILE]

Maps: uniform random obstacles (density 0.15), start and goal free, connected and at
least G/2 apart (octile). Times are plan_route wall times (validation included).
Service latency (needs the built workspace sourced: `. tools/env.sh`): the installed
planner executable in its own process, a 16x16 map published on the map topic, then
--clients client nodes (one thread each) each sending --requests GA_ACO requests one
after another, all at once; latency is call to answer, in ms (service_p50_ms, _p99_ms).
--seed: an evaluation seed (uav_crowd_common.seeds; the maps' generator, the service requests
take seed + 1, also one). Last line: one JSON object, its "seeds" by role.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

import numpy as np

import stopping

ROOT = pathlib.Path(__file__).resolve().parents[1]
for pkg in ("sim_world", "planner_node", "uav_crowd_common"):
    sys.path.insert(0, str(ROOT / "src" / pkg))

from planner_node.core.cost import CostGrid, CostWeights  # noqa: E402
from planner_node.core.paths import reachable  # noqa: E402
from planner_node.core.plan import plan_route  # noqa: E402
from sim_world.core.grid_map import GridMap  # noqa: E402
from uav_crowd_common.seeds import PLANNER_EVAL_SEED, by_role, require_or_exit  # noqa: E402

from results_out import add_out, run as run_recorded  # noqa: E402

ALGOS = ("GA", "ACO", "GA_ACO")


def random_case(size: int, rng: np.random.Generator, density: float = 0.15):
    """A random map with a free, connected start/goal pair at least size/2 apart."""
    while True:
        obs = rng.random((size, size)) < density
        gm = GridMap(size=size, obstacles=obs)
        free = np.argwhere(~obs)
        for _ in range(20):
            s, g = free[rng.integers(len(free), size=2)]
            if max(abs(s - g)) < size // 2:
                continue
            cg = CostGrid(gm, CostWeights(), 8)
            if reachable(cg, cg.flat(s), cg.flat(g)):
                return gm, (int(s[0]), int(s[1])), (int(g[0]), int(g[1]))


def scenario_cases(folder: str, seed: int = 0):
    """(GridMap, start, goal) from scenario files: UAV start i heads to task i mod m
    (ScenarioConfig files are sampled once with the seed). None if no loader exists."""
    try:
        from sim_world.core.scenario import sample_episode
        from sim_world.core.scenario_io import load_scenarios
    except ImportError:
        return None
    cases = []
    for sc in load_scenarios(folder):
        ep = sc if hasattr(sc, "grid") else sample_episode(sc, seed)
        goals = [tuple(int(v) for v in t.goal) for t in ep.tasks]
        for i, s in enumerate(np.asarray(ep.starts).reshape(-1, 2)):
            if goals:
                cases.append((ep.grid, (int(s[0]), int(s[1])), goals[i % len(goals)]))
    return cases


def run(cases, budget, progress):
    ratios = {a: [] for a in ALGOS}
    times = {a: [] for a in ALGOS + ("ASTAR",)}
    for i, (gm, s, g) in enumerate(progress(cases)):
        ref = plan_route(gm, s, g, "ASTAR", time_budget_s=budget, seed=i)
        if not ref.success:
            continue
        times["ASTAR"].append(ref.time_s)
        for a in ALGOS:
            r = plan_route(gm, s, g, a, time_budget_s=budget, seed=i)
            times[a].append(r.time_s)
            ratios[a].append(r.cost.J / ref.cost.J if r.success else float("inf"))
    return ratios, times


def summary(name, ratios, times):
    print(f"== {name}: {len(times['ASTAR'])} maps")
    ta = float(np.median(times["ASTAR"]))
    print(f"  ASTAR   median time {1e3 * ta:8.2f} ms")
    for a in ALGOS:
        r = np.asarray(ratios[a])
        t = float(np.median(times[a]))
        print(f"  {a:7s} J/J* median {np.median(r):.4f}  p95 {np.percentile(r, 95):.4f}  "
              f"max {r.max():.4f}  optimal {np.mean(r <= 1 + 1e-9):.0%}  "
              f"median time {1e3 * t:8.2f} ms ({t / ta:.1f}x A*)")


def _warm_up(executor, client, req, index, retries, tries: int = 5):
    """One untimed A* call, retried: a new client's first response can be lost while the
    server has not yet discovered the client's response reader (a DDS discovery race)."""
    from uav_crowd_msgs.srv import PlanRoute

    warm = PlanRoute.Request(**_fields(req))
    warm.algorithm = PlanRoute.Request.ALGO_ASTAR
    for _ in range(tries):
        future = client.call_async(warm)
        executor.spin_until_future_complete(future, timeout_sec=2.0)
        if future.done():
            return
        client.remove_pending_request(future)
        retries.append(index)


def _client_loop(context, index, req, n_requests, barrier, latencies, failures, retries):
    """One client node on its own executor: a warm-up call, then n_requests calls in a row,
    each timed."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from uav_crowd_common import names, qos
    from uav_crowd_msgs.srv import PlanRoute

    node = rclpy.create_node(f"bench_client_{index}", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    client = node.create_client(PlanRoute, names.SRV_PLAN_ROUTE, qos_profile=qos.SERVICE)
    try:
        if not client.wait_for_service(timeout_sec=20.0):
            failures.append(f"client {index}: service not found")
        _warm_up(executor, client, req, index, retries)
        barrier.wait(timeout=60.0)
        for k in range(n_requests):
            req.seed = 1000 * index + k
            t0 = time.perf_counter()
            future = client.call_async(req)
            executor.spin_until_future_complete(future, timeout_sec=10.0)
            if not future.done():
                client.remove_pending_request(future)
                failures.append(f"client {index}: request {k} timed out")
            elif not future.result().success:
                failures.append(f"client {index}: {future.result().message}")
            else:
                latencies.append(time.perf_counter() - t0)
    finally:
        executor.remove_node(node)
        node.destroy_node()
        executor.shutdown()


def service_latency(n_clients: int, n_requests: int, seed: int, budget: float):
    """p50/p99 PlanRoute latency (ms) of the planner node in its own process under
    n_clients concurrent clients; also the failures seen."""
    import os
    import signal
    import subprocess
    import tempfile
    import threading

    import rclpy

    from sim_world.conversions import cell_msg, grid_map_to_msg
    from uav_crowd_bringup.launcher import find_executable
    from uav_crowd_common import names, qos
    from uav_crowd_msgs.msg import GridMap as GridMapMsg
    from uav_crowd_msgs.srv import PlanRoute

    domain = int(os.environ.get("ROS_DOMAIN_ID") or 101 + os.getpid() % 100)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONUNBUFFERED="1")
    os.environ.update(ROS_DOMAIN_ID=env["ROS_DOMAIN_ID"], ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    gm, start, goal = random_case(16, np.random.default_rng(seed))
    gm.version = 1
    log = tempfile.TemporaryFile(mode="w+")
    exe = find_executable("planner_node", "planner")
    proc = stopping.popen([str(exe), "--ros-args", "-p", f"max_time_budget_s:={float(budget)}"],
                          env=env, stdout=log, stderr=subprocess.STDOUT)
    context = rclpy.Context()
    stopping.ros_init(context=context, domain_id=domain)
    latencies, failures, retries = [], [], []
    try:
        pub_node = rclpy.create_node("bench_map", context=context)
        pub = pub_node.create_publisher(GridMapMsg, names.WORLD_MAP, qos.MAP)
        pub.publish(grid_map_to_msg(gm, action_set=8))
        req = PlanRoute.Request(map_version=1, start=cell_msg(start), goal=cell_msg(goal),
                                algorithm=PlanRoute.Request.ALGO_GA_ACO, time_budget_s=budget)
        _wait_for_map(context, req, proc)
        barrier = threading.Barrier(n_clients)
        threads = [threading.Thread(target=_client_loop, daemon=True,
                                    args=(context, i, PlanRoute.Request(**_fields(req)), n_requests,
                                          barrier, latencies, failures, retries))
                   for i in range(n_clients)]
        t0 = time.perf_counter()
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=120.0)
        wall = time.perf_counter() - t0
        pub_node.destroy_node()
    finally:
        context.try_shutdown()
        proc.send_signal(signal.SIGINT)
        try:
            code = proc.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            code = proc.wait()
        if code != 0:
            log.seek(0)
            print(f"planner node exited with {code}:\n{log.read()[-2000:]}")
        log.close()
    if not latencies:
        raise RuntimeError(f"no PlanRoute answers; failures: {failures[:5]}")
    ms = 1e3 * np.asarray(latencies)
    print(f"== service: {n_clients} clients x {n_requests} GA_ACO requests (16x16), "
          f"{len(ms)} answered in {wall:.1f} s ({len(ms) / wall:.0f}/s), {len(failures)} failed "
          f"({len(retries)} warm-up calls lost to discovery and retried)")
    print(f"  latency p50 {np.percentile(ms, 50):.1f} ms  p99 {np.percentile(ms, 99):.1f} ms  "
          f"max {ms.max():.1f} ms")
    for f in failures[:5]:
        print("  failure:", f)
    return float(np.percentile(ms, 50)), float(np.percentile(ms, 99)), len(failures)


def _fields(req):
    return {name: getattr(req, name) for name in req.get_fields_and_field_types()}


def _wait_for_map(context, req, proc, timeout_s: float = 30.0):
    """Until the planner answers a request on the published map (it has the map)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from uav_crowd_common import names, qos
    from uav_crowd_msgs.srv import PlanRoute

    node = rclpy.create_node("bench_warmup", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    client = node.create_client(PlanRoute, names.SRV_PLAN_ROUTE, qos_profile=qos.SERVICE)
    deadline = time.monotonic() + timeout_s
    try:
        while time.monotonic() < deadline:
            if proc.poll() is not None:
                raise RuntimeError(f"planner node exited with {proc.returncode}")
            if client.wait_for_service(timeout_sec=1.0):
                future = client.call_async(req)
                executor.spin_until_future_complete(future, timeout_sec=5.0)
                if future.done() and future.result().success:
                    return
                if not future.done():
                    client.remove_pending_request(future)
            time.sleep(0.1)
        raise RuntimeError("the planner node never answered on the published map")
    finally:
        executor.remove_node(node)
        node.destroy_node()
        executor.shutdown()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n16", type=int, default=200)
    ap.add_argument("--n32", type=int, default=100)
    ap.add_argument("--seed", type=int, default=PLANNER_EVAL_SEED, help="evaluation seed")
    ap.add_argument("--budget", type=float, default=5.0, help="time budget per plan, s")
    ap.add_argument("--scenario", default=None, help="folder of scenario files")
    ap.add_argument("--skip-service", action="store_true", help="skip the ROS service latency")
    ap.add_argument("--clients", type=int, default=20, help="concurrent service clients")
    ap.add_argument("--requests", type=int, default=25, help="requests per service client")
    ap.add_argument("--service-budget", type=float, default=1.0,
                    help="time budget of each service request, s")
    add_out(ap)
    args = ap.parse_args(argv)
    stopping.stop_on_signals()
    require_or_exit("planner_quality", "evaluation", [args.seed, args.seed + 1], "--seed")
    return run_recorded(args.out, lambda: _main(args), argv)


def _main(args) -> int:
    try:
        from tqdm import tqdm as progress
    except ImportError:
        progress = lambda x: x  # noqa: E731
    rng = np.random.default_rng(args.seed)
    sets = {"16x16": [random_case(16, rng) for _ in range(args.n16)],
            "32x32": [random_case(32, rng) for _ in range(args.n32)]}
    if args.scenario:
        cases = scenario_cases(args.scenario, args.seed)
        if cases is None:
            print(f"--scenario {args.scenario}: sim_world.core.scenario_io.load_scenarios "
                  "does not exist yet; skipped")
        elif not cases:
            print(f"--scenario {args.scenario}: no (map, start, goal) cases could be read; skipped")
        else:
            sets["scenario"] = cases
    all_r = {a: [] for a in ALGOS}
    all_t = {a: [] for a in ALGOS + ("ASTAR",)}
    t0 = time.perf_counter()
    for name, cases in sets.items():
        r, t = run(cases, args.budget, progress)
        summary(name, r, t)
        for a in all_r:
            all_r[a] += r[a]
        for a in all_t:
            all_t[a] += t[a]
    summary("all", all_r, all_t)
    med = {a.lower(): float(np.median(all_t[a])) for a in all_t}
    per_map = np.asarray(all_t["GA_ACO"]) / np.asarray(all_t["ASTAR"])
    out = {
        "ratio_median": {a.lower(): round(float(np.median(all_r[a])), 4) for a in ALGOS},
        "ratio_p95": {a.lower(): round(float(np.percentile(all_r[a], 95)), 4) for a in ALGOS},
        "time_ratio_vs_astar": round(med["ga_aco"] / med["astar"], 2),
        "time_ratio_vs_astar_per_map_median": round(float(np.median(per_map)), 2),
        "median_time_ms": {a: round(1e3 * v, 3) for a, v in med.items()},
        "n_maps": len(all_t["ASTAR"]),
    }
    if not args.skip_service:
        p50, p99, n_failed = service_latency(args.clients, args.requests, args.seed + 1,
                                             args.service_budget)
        out.update(service_p50_ms=round(p50, 2), service_p99_ms=round(p99, 2),
                   service_failures=n_failed, service_clients=args.clients)
    out |= {
        "wall_s": round(time.perf_counter() - t0, 1),
        "seeds": by_role(evaluation=[args.seed] + ([] if args.skip_service else [args.seed + 1])),
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Planner quality benchmark: J of GA, ACO and GA_ACO relative to A*'s optimum, and
planning time relative to A*, on seeded random maps (and optional scenario maps).

    python benchmarks/planner_quality.py [--n16 200] [--n32 100] [--scenario FOLDER]

Maps: uniform random obstacles (density 0.15), start and goal free, connected and at
least G/2 apart (octile). Times are plan_route wall times (validation included).
The ROS service latency (service_p99_ms) is added by the planner node's benchmark.
Last line: one JSON object.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
for pkg in ("sim_world", "planner_node"):
    sys.path.insert(0, str(ROOT / "src" / pkg))

from planner_node.core.cost import CostGrid, CostWeights  # noqa: E402
from planner_node.core.paths import reachable  # noqa: E402
from planner_node.core.plan import plan_route  # noqa: E402
from sim_world.core.grid_map import GridMap  # noqa: E402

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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n16", type=int, default=200)
    ap.add_argument("--n32", type=int, default=100)
    ap.add_argument("--seed", type=int, default=12345)
    ap.add_argument("--budget", type=float, default=5.0, help="time budget per plan, s")
    ap.add_argument("--scenario", default=None, help="folder of scenario files")
    args = ap.parse_args(argv)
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
        "wall_s": round(time.perf_counter() - t0, 1),
    }
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()

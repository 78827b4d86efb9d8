"""Latency of one dispatch decision (Algorithm 3: Eqs. (11)-(13) + conflict-free sampling).

Measures `dispatch_decision` for N UAVs x m queued tasks on random positions, batteries,
capacities and reps: p50 and p99 over repeated decisions for N=50, m=100 (target p99 <= 2 ms),
a scaling table N in {3, 10, 50, 200} x m in {10, 100, 1000} (p50 ms and ns per N*m pair,
which stays roughly flat if the cost is O(N*m)), and the Orchestrator facade round
(building the arrays from its dicts) at N=50, m=100.
Usage: python benchmarks/dispatch_latency.py [--reps 2000]
Last line: one JSON object.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "src" / "edge_orchestrator"))
from edge_orchestrator.core.dispatch import DispatchParams, dispatch_decision  # noqa: E402

GRID = 16


def problem(n, m, seed=0):
    rng = np.random.default_rng(seed)
    return dict(uav_cells=rng.integers(0, GRID, (n, 2)), battery=rng.uniform(0.1, 1.0, n),
                payload_capacity=rng.uniform(0.5, 2.0, n), energy_capacity=np.full(n, 200.0),
                rep=rng.uniform(0.0, 1.0, n), task_cells=rng.integers(0, GRID, (m, 2)),
                payload_req=rng.uniform(0.0, 1.5, m), urgency=rng.uniform(0.1, 1.0, m),
                tau=rng.uniform(0.5, 2.0, m), zone_safe=rng.random(m) > 0.1)


def time_decisions(n, m, reps):
    prob, params, rng = problem(n, m), DispatchParams(), np.random.default_rng(1)
    for _ in range(min(20, reps)):
        dispatch_decision(**prob, params=params, rng=rng)
    out = np.empty(reps)
    for k in range(reps):
        t0 = time.perf_counter()
        dispatch_decision(**prob, params=params, rng=rng)
        out[k] = time.perf_counter() - t0
    return out * 1e3


def time_facade(n, m, reps):
    from edge_orchestrator.core.credentials import make_throwaway_secret
    from edge_orchestrator.core.messages import Participant
    from edge_orchestrator.core.orchestrator import Orchestrator, OrchestratorConfig
    from edge_orchestrator.core.registry import UavProfile
    orch = Orchestrator(OrchestratorConfig(max_tasks=m * (reps + 50)), make_throwaway_secret(), 0)
    rng = np.random.default_rng(2)
    parts = []
    for i in range(n):
        cred = orch.issue_credential(f"u{i}", 0.0)
        orch.register(f"u{i}", UavProfile(rep_prior=0.8), cred.token, 0.0)
        parts.append(Participant(cred))
    out = []
    for k in range(reps):
        orch.new_episode(0.0)
        for i, p in enumerate(parts):
            orch.report_status(p.status(tuple(int(v) for v in rng.integers(0, GRID, 2)), 1.0, 0.0), 0.0)
        for j in range(m):
            orch.submit_task(f"t{j}", tuple(int(v) for v in rng.integers(0, GRID, 2)), 0.5, 0.0, 100, 1.0, 0.0)
        t0 = time.perf_counter()
        orch.dispatch_round(1.0)
        out.append(time.perf_counter() - t0)
    return np.array(out) * 1e3


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=2000)
    args = ap.parse_args()
    lat = time_decisions(50, 100, args.reps)
    p50, p99 = float(np.percentile(lat, 50)), float(np.percentile(lat, 99))
    print(f"dispatch decision N=50 m=100 ({args.reps} reps): p50 {p50:.3f} ms  p99 {p99:.3f} ms"
          f"  (target p99 <= 2 ms: {'PASS' if p99 <= 2.0 else 'FAIL'})")
    fac = time_facade(50, 100, max(50, args.reps // 20))
    print(f"orchestrator.dispatch_round N=50 m=100: p50 {np.percentile(fac, 50):.3f} ms"
          f"  p99 {np.percentile(fac, 99):.3f} ms")
    table = []
    print(f"{'N':>5} {'m':>6} {'p50 ms':>9} {'p99 ms':>9} {'ns/(N*m)':>10}")
    for n in (3, 10, 50, 200):
        for m in (10, 100, 1000):
            reps = max(30, min(args.reps, int(2e6 / (n * m))))
            t = time_decisions(n, m, reps)
            row = {"N": n, "m": m, "p50_ms": round(float(np.percentile(t, 50)), 4),
                   "p99_ms": round(float(np.percentile(t, 99)), 4),
                   "ns_per_pair": round(float(np.percentile(t, 50)) * 1e6 / (n * m), 1)}
            table.append(row)
            print(f"{n:>5} {m:>6} {row['p50_ms']:>9.4f} {row['p99_ms']:>9.4f} {row['ns_per_pair']:>10.1f}")
    print(json.dumps({"p50_ms_n50_m100": round(p50, 4), "p99_ms_n50_m100": round(p99, 4),
                      "facade_p99_ms_n50_m100": round(float(np.percentile(fac, 99)), 4),
                      "target_p99_ms": 2.0, "table": table}))


if __name__ == "__main__":
    main()

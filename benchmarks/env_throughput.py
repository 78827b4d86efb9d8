"""Agent-steps per second of BatchWorld.step vs Farama MiniGrid (MiniGrid-Empty-16x16-v0).

An agent-step is one UAV of one environment advanced by one tick: B * N per step() call.
Episodes run t_max = 200 ticks between resets (resets are outside the timed region; a UAV
that arrives stops, as the rules say, and the arrived share is reported). Energy is large so
UAVs do not run dry. Random actions are drawn up front. MiniGrid is stepped with random
actions (reset on episode end, inside its timing, as a Gymnasium loop would). Peak memory:
tracemalloc peak of numpy allocations during the timed world steps, and the process max RSS.

Usage: python benchmarks/env_throughput.py [--seconds S]   (last line: one JSON object)
"""
from __future__ import annotations

import argparse
import json
import pathlib
import resource
import sys
import time
import tracemalloc

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "src" / "sim_world"))
from sim_world.core.batch import BatchWorld  # noqa: E402
from sim_world.core.config import ScenarioConfig  # noqa: E402
from sim_world.core.scenario import sample_episodes  # noqa: E402

BATCHES = (1, 64, 1024, 4096)


def bench_world(B: int, N: int, seconds: float, n_specs: int = 64, **stress) -> dict:
    cfg = ScenarioConfig(n_uavs=N, energy_budget=1e6, **stress)
    pool = sample_episodes(cfg, 0, min(n_specs, B))
    specs = [pool[i % len(pool)] for i in range(B)]
    world = BatchWorld(specs)
    rng = np.random.default_rng(0)
    acts = [rng.integers(0, 8, (B, N)).astype(np.int64) for _ in range(64)]
    steps, elapsed, arrived, k = 0, 0.0, [], 0
    while elapsed < seconds:
        world.reset(specs)
        t0 = time.perf_counter()
        for _ in range(cfg.t_max):
            world.step(acts[k % 64])
            k += 1
        elapsed += time.perf_counter() - t0
        steps += cfg.t_max
        arrived.append(float(world.arrived.mean()))
    tracemalloc.start()
    world.reset(specs)
    for i in range(20):
        world.step(acts[i])
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return {"agent_steps_per_s": steps * B * N / elapsed, "step_us": elapsed / steps * 1e6,
            "arrived_share_at_t_max": float(np.mean(arrived)), "tracemalloc_peak_step_bytes": peak}


def bench_minigrid(seconds: float) -> tuple[float, str]:
    import gymnasium as gym
    import minigrid

    env = gym.make("MiniGrid-Empty-16x16-v0")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    n_act = env.action_space.n
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for a in rng.integers(0, n_act, 256):
            _, _, term, trunc, _ = env.step(int(a))
            if term or trunc:
                env.reset()
        n += 256
    return n / (time.perf_counter() - t0), minigrid.__version__


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=2.0, help="timed seconds per measurement")
    args = ap.parse_args()
    results = {}
    for N in (1, 5):
        for B in BATCHES:
            r = bench_world(B, N, args.seconds)
            results[(N, B)] = r
            print(f"BatchWorld N={N} B={B:5d}: {r['agent_steps_per_s']:14,.0f} agent-steps/s "
                  f"({r['step_us']:8.1f} us/step, arrived {r['arrived_share_at_t_max']:.2f}, "
                  f"tracemalloc peak {r['tracemalloc_peak_step_bytes'] / 2**20:.1f} MiB)")
    stressed = bench_world(4096, 5, args.seconds, unreliable_ratio=0.4, p_drop=0.2)
    print(f"BatchWorld N=5 B= 4096 stressed (r=0.4, p_drop=0.2): {stressed['agent_steps_per_s']:14,.0f} agent-steps/s")
    mg, mg_version = bench_minigrid(args.seconds)
    print(f"MiniGrid {mg_version} MiniGrid-Empty-16x16-v0: {mg:,.0f} steps/s")
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    n1 = {B: round(results[(1, B)]["agent_steps_per_s"]) for B in BATCHES}
    n5 = {B: round(results[(5, B)]["agent_steps_per_s"]) for B in BATCHES}
    ratio = n1[4096] / mg
    print(f"ratio at B=4096 (N=1): {ratio:,.0f}x MiniGrid; N=5: {n5[4096] / mg:,.0f}x; peak RSS {rss / 2**20:.0f} MiB")
    print(json.dumps({"steps_per_s": n1, "steps_per_s_n5": n5, "minigrid_steps_per_s": round(mg),
                      "minigrid_version": mg_version, "ratio_vs_minigrid": round(ratio, 1),
                      "ratio_vs_minigrid_n5": round(n5[4096] / mg, 1),
                      "steps_per_s_n5_b4096_stressed": round(stressed["agent_steps_per_s"]),
                      "target_met": bool(n1[4096] >= 5e6 and ratio >= 1000),
                      "peak_rss_bytes": rss,
                      "tracemalloc_peak_step_bytes": {f"N{N}_B{B}": r["tracemalloc_peak_step_bytes"]
                                                      for (N, B), r in results.items()}}))


if __name__ == "__main__":
    main()

"""Agent-steps per second of BatchWorld.step (and of step + `local` observation + reward) vs
Farama MiniGrid (MiniGrid-Empty-16x16-v0) and POGEMA.

An agent-step is one UAV of one environment advanced by one tick: B * N per step() call.
Episodes run t_max = 200 ticks between resets (resets are outside the timed region; a UAV
that arrives stops, as the rules say, and the arrived share is reported). Energy is large so
UAVs do not run dry. Random actions are drawn up front. MiniGrid is stepped with random
actions (reset on episode end, inside its timing, as a Gymnasium loop would). Peak memory:
tracemalloc peak of numpy allocations during the timed world steps, and the process max RSS.

What a learner consumes: step() + the `local` observation (LocalObserver, window radius R,
3 x (2R+1)^2 channels) + step_reward, timed together at B = 1, 64, 1024, 4096 and N = 1, 5.
POGEMA (pogema==1.4.0, the partially observable multi-agent grid benchmark) runs the same
window radius, a 16x16 grid at density 0.15 and N = 1, 5 and 64 agents (its fast regime), in
the same run, from its own venv, since it pins gymnasium 0.28 / numpy 1.26 (not the
project's): `python -m venv .venv-peers && .venv-peers/bin/pip install -r
benchmarks/requirements-peers.txt` (--peers-python names another interpreter; POGEMA is
left out, with ratio_vs_pogema null, when none is there). ratio_vs_pogema = ours at
B = 4096, N = 1 over POGEMA's best N.

Usage: python benchmarks/env_throughput.py [--seconds S] [--radius R] [--peers-python PY] [--out FILE]
Maps: evaluation seed EVAL_SEED (uav_crowd_common.seeds; MiniGrid and POGEMA their own seed 0).
(last line: one JSON object, its "seeds" by role)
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

import stopping

for _pkg in ("sim_world", "uav_crowd_common"):
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "src" / _pkg))
from sim_world.core.batch import BatchWorld  # noqa: E402
from sim_world.core.config import ScenarioConfig  # noqa: E402
from sim_world.core.observation import LocalObserver  # noqa: E402
from sim_world.core.reward import step_reward  # noqa: E402
from sim_world.core.scenario import sample_episodes  # noqa: E402
from uav_crowd_common.seeds import EVAL_SEED as SEED, by_role  # noqa: E402

from results_out import add_out, run  # noqa: E402

BATCHES = (1, 64, 1024, 4096)
ROOT = pathlib.Path(__file__).resolve().parents[1]
POGEMA_AGENTS = (1, 5, 64)


def bench_world(B: int, N: int, seconds: float, n_specs: int = 64, **stress) -> dict:
    cfg = ScenarioConfig(n_uavs=N, energy_budget=1e6, **stress)
    pool = sample_episodes(cfg, SEED, min(n_specs, B))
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


def bench_local(B: int, N: int, seconds: float, radius: int) -> float:
    """Agent-steps/s of step() + LocalObserver + step_reward (resets outside the timing)."""
    cfg = ScenarioConfig(n_uavs=N, energy_budget=1e6)
    pool = sample_episodes(cfg, SEED, min(64, B))
    specs = [pool[i % len(pool)] for i in range(B)]
    world, observe = BatchWorld(specs), LocalObserver(radius)
    rng = np.random.default_rng(0)
    acts = [rng.integers(0, 8, (B, N)).astype(np.int64) for _ in range(64)]
    steps, elapsed, k = 0, 0.0, 0
    while elapsed < seconds:
        world.reset(specs)
        observe(world)
        t0 = time.perf_counter()
        for _ in range(cfg.t_max):
            info = world.step(acts[k % 64])
            observe(world)
            step_reward(info)
            k += 1
        elapsed += time.perf_counter() - t0
        steps += cfg.t_max
    return steps * B * N / elapsed


def bench_pogema(python: pathlib.Path, agents: int, radius: int, seconds: float) -> dict:
    cmd = [str(python), str(ROOT / "benchmarks" / "pogema_peer.py"), "--agents", str(agents), "--radius",
           str(radius), "--size", "16", "--density", "0.15", "--seconds", str(seconds)]
    return json.loads(stopping.run(cmd, check=True, capture_output=True, text=True).stdout.splitlines()[-1])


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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=2.0, help="timed seconds per measurement")
    ap.add_argument("--radius", type=int, default=3, help="local window radius R (both sides)")
    ap.add_argument("--peers-python", type=pathlib.Path, default=ROOT / ".venv-peers" / "bin" / "python",
                    help="interpreter with pogema==1.4.0 (benchmarks/requirements-peers.txt)")
    add_out(ap)
    args = ap.parse_args()
    stopping.stop_on_signals()
    return run(args.out, lambda: _main(args))


def _main(args) -> None:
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
    local = {}
    for N in (1, 5):
        for B in BATCHES:
            local[(N, B)] = bench_local(B, N, args.seconds, args.radius)
            print(f"step + local obs (R={args.radius}) + reward N={N} B={B:5d}: {local[(N, B)]:14,.0f} agent-steps/s")
    pogema, pg_version = {}, None
    if args.peers_python.exists():
        for n in POGEMA_AGENTS:
            r = bench_pogema(args.peers_python, n, args.radius, args.seconds)
            pogema[n], pg_version = r["agent_steps_per_s"], r["version"]
            print(f"POGEMA {pg_version} N={n:3d} R={args.radius}: {pogema[n]:14,.0f} agent-steps/s")
    else:
        shown = args.peers_python.relative_to(ROOT) if args.peers_python.is_relative_to(ROOT) else args.peers_python.name
        print(f"POGEMA left out: no {shown} (see benchmarks/requirements-peers.txt)")   # no machine path
    lo1 = {B: round(local[(1, B)]) for B in BATCHES}
    lo5 = {B: round(local[(5, B)]) for B in BATCHES}
    best_pg = max(pogema.values()) if pogema else None
    ratio_pg = round(lo1[4096] / best_pg, 1) if best_pg else None
    if best_pg:
        print(f"local obs at B=4096: {ratio_pg:,.1f}x POGEMA's best (N={max(pogema, key=pogema.get)}); "
              f"N=5: {lo5[4096] / best_pg:,.1f}x")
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
                      "local_obs_radius": args.radius, "local_obs_steps_per_s": lo1,
                      "local_obs_steps_per_s_n5": lo5, "pogema_version": pg_version,
                      "pogema_steps_per_s": {n: round(v) for n, v in pogema.items()},
                      "ratio_vs_pogema": ratio_pg,
                      "ratio_vs_pogema_n5": round(lo5[4096] / best_pg, 1) if best_pg else None,
                      "local_target_met": bool(best_pg and lo1[4096] >= 5e6 and ratio_pg >= 40),
                      "peak_rss_bytes": rss,
                      "tracemalloc_peak_step_bytes": {f"N{N}_B{B}": r["tracemalloc_peak_step_bytes"]
                                                      for (N, B), r in results.items()},
                      "seeds": by_role(evaluation=[SEED])}))


if __name__ == "__main__":
    sys.exit(main())

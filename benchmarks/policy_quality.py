"""Quality of the shipped navigation policies (issue 4).

The four shipped checkpoints (ppo4, ppo8, dqn4, dqn8) on held-out random maps (EVAL_SEED,
never used in training), T_max = 200, one UAV per map, goal = the disaster region:
  main    500 maps, 16x16, density 0.15, the policy alone (no route guidance)
          targets: success >= 0.97, mean ReachSteps <= 1.15 x BFS shortest path,
          Coll <= 0.005 event/step
  sweeps  G = 12, G = 20, density 0.25 (no retraining), policy alone and guided by the
          planner's GA_ACO waypoints (local goal = the path cell `lookahead` ahead)
Also the p50 latency of one act() on one observation (target < 0.2 ms).
Last line: JSON {"success", "reach_ratio", "coll"} keyed by policy (main setting), plus
"sweeps" and "act_p50_ms".

  python benchmarks/policy_quality.py [--maps 500] [--sweep-maps 200] [--quick]
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

_ROOT = pathlib.Path(__file__).resolve().parents[1]
for pkg in ("sim_world", "planner_node", "uav_agent"):
    sys.path.insert(0, str(_ROOT / "src" / pkg))

import numpy as np  # noqa: E402

from sim_world.core.config import ScenarioConfig  # noqa: E402
from uav_agent.core.evaluation import EVAL_SEED, evaluate_policy, held_out_specs  # noqa: E402
from uav_agent.core.policy import SHIPPED, load_policy  # noqa: E402

TARGETS = {"success": 0.97, "reach_ratio": 1.15, "coll": 0.005}


def act_latency_ms(policy, n: int = 5000) -> float:
    obs = np.random.default_rng(0).uniform(-1, 1, (n, policy.obs_dim)).astype(np.float32)
    times = np.empty(n)
    for i in range(n):
        t = time.perf_counter()
        policy.act(obs[i])
        times[i] = time.perf_counter() - t
    return float(np.median(times) * 1e3)


def fmt(res: dict) -> str:
    s = [f"{k}={res[k][0]:.4f}±{res[k][1]:.4f}" for k in ("success", "reach_steps", "reach_ratio",
                                                           "coll", "energy_left")]
    return " ".join(s)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--maps", type=int, default=500)
    p.add_argument("--sweep-maps", type=int, default=200)
    p.add_argument("--lookahead", type=int, default=3)
    p.add_argument("--quick", action="store_true", help="100 main maps, 30 per sweep")
    a = p.parse_args(argv)
    if a.quick:
        a.maps, a.sweep_maps = 100, 30
    policies = {name: load_policy(name) for name in SHIPPED}
    out = {"success": {}, "reach_ratio": {}, "coll": {}, "act_p50_ms": {}, "sweeps": {}}
    print(f"main: {a.maps} held-out maps (seed {EVAL_SEED}), G=16, density 0.15, T_max=200, no guidance")
    ok = True
    for name, pol in policies.items():
        cfg = ScenarioConfig(grid_size=16, obstacle_density=0.15, n_uavs=1, t_max=200)
        t = time.perf_counter()
        r = evaluate_policy(pol, cfg, n_maps=a.maps)
        for k in TARGETS:
            out[k][name] = round(r[k][0], 5)
        passed = (r["success"][0] >= TARGETS["success"] and r["reach_ratio"][0] <= TARGETS["reach_ratio"]
                  and r["coll"][0] <= TARGETS["coll"])
        ok &= passed
        print(f"  {name}: {fmt(r)}  [{'PASS' if passed else 'FAIL'}] ({time.perf_counter() - t:.1f}s)")
    sweeps = {"G12": dict(grid_size=12), "G20": dict(grid_size=20), "density0.25": dict(obstacle_density=0.25)}
    for label, change in sweeps.items():
        cfg = ScenarioConfig(**{**dict(grid_size=16, obstacle_density=0.15, n_uavs=1, t_max=200), **change})
        for a_set in (4, 8):
            specs = held_out_specs(cfg.replace(action_set=a_set), a.sweep_maps)
            for name, pol in policies.items():
                if pol.action_set != a_set:
                    continue
                for guide in (None, "GA_ACO"):
                    r = evaluate_policy(pol, specs=specs, guidance=guide, lookahead=a.lookahead)
                    key = f"{label}/{'guided' if guide else 'alone'}"
                    out["sweeps"].setdefault(key, {})[name] = {k: round(r[k][0], 4) for k in TARGETS}
                    print(f"  {key:22s} {name}: {fmt(r)}")
    print("act() latency, one observation (numpy MLP):")
    for name, pol in policies.items():
        out["act_p50_ms"][name] = round(act_latency_ms(pol), 4)
        print(f"  {name}: p50 {out['act_p50_ms'][name]:.4f} ms")
    out["all_targets_met"] = bool(ok)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The navigation design constants swept on tuning maps (`policy_quality.py --sweep`).

Lookahead L (mission.LOOKAHEAD["local"]), the stall rule m (mission.STALL), the take-off gap
and clearance (takeoff.TakeoffRule) were first chosen on the maps they were then reported on.
Here each is varied alone around the chosen values, the others held, with ppo8_local flying
the GA_ACO planner's routes (the proposed stack), N UAVs from the depot, on tuning maps only
(--tune-seed; the evaluation maps stay unseen). Per value: Success, conflicts per UAV-step and
ReachTicks pooled over the families. The best value of each constant: the highest Success
among the values that meet policy_quality's conflict target (<= 0.01 per UAV-step on random
maps, what the take-off rule is for), then the fewest conflicts, then the fewest ticks; the chosen
value is set beside it with a paired permutation test of Success over maps (same maps, same
random numbers): chosen_wins (the chosen value is the best) and chosen_within_noise (the
best is not better at p < 0.05).
Last line: JSON {"sweep": "navigation", "chosen", "rows", "best", "chosen_wins",
"chosen_within_noise", "seeds"}.
"""
from __future__ import annotations

import json
import sys

import numpy as np
from tqdm import tqdm

from policy_quality import TARGETS, cell, policy_for
from uav_agent.core.evaluation import run_episodes
from uav_agent.core.takeoff import TakeoffRule
from uav_crowd_common.seeds import by_role
from uav_crowd_eval.stats import paired_permutation_test

GRID = {"lookahead": (1, 2, 3, 4), "stall": (0, 5, 10, 20), "takeoff_gap": (0, 1, 2, 3),
        "takeoff_clearance": (0, 1, 2)}
GUIDE = "GA_ACO"
CAPPED_FAMILY, CONFLICT_CAP = "random", TARGETS["conflicts_per_step.local.random.rl_ga_aco"][1]


def _fly(cfg: dict, specs: dict, a) -> dict:
    """One configuration on every family: pooled figures and the per-map success."""
    rule = TakeoffRule(cfg["takeoff_gap"], cfg["takeoff_clearance"])
    cells = [cell(run_episodes(policy_for("rl_ga_aco", "local"), sp, GUIDE, cfg["lookahead"], a.budget_s,
                               rule, cfg["stall"] or None), a.n_uavs) for sp in specs.values()]
    ticks = [c["reach_ticks"] for c in cells if c["reach_ticks"] is not None]
    return {"success": float(np.mean([c["success"] for c in cells])),
            "conflicts_per_step": float(np.mean([c["conflicts_per_step"] for c in cells])),
            "reach_ticks": float(np.mean(ticks)) if ticks else None,
            "per_map_success": np.concatenate([c["per_map_success"] for c in cells]),
            **{f"success.{f}": round(c["success"], 4) for f, c in zip(specs, cells)},
            **{f"conflicts.{f}": round(c["conflicts_per_step"], 5) for f, c in zip(specs, cells)}}


def _rank(r: dict) -> tuple:
    capped = r.get(f"conflicts.{CAPPED_FAMILY}", r["conflicts_per_step"])
    return (capped > CONFLICT_CAP, -round(r["success"], 6), round(r["conflicts_per_step"], 6), r["reach_ticks"] or np.inf)


def sweep(specs: dict, chosen: dict, a) -> int:
    """Each constant of GRID alone around `chosen`, on the tuning maps of `specs` {family: specs}."""
    configs = {tuple(sorted({**chosen, k: v}.items())) for k, values in GRID.items() for v in values}
    seen = {}
    for key in tqdm(sorted(configs), desc="nav sweep", unit="config", file=sys.stderr):
        seen[key] = _fly(dict(key), specs, a)
    n_maps = len(next(iter(specs.values())))
    print(f"navigation sweep on tuning maps (seed {a.tune_seed}): {n_maps} maps per family "
          f"({', '.join(specs)}), N = {a.n_uavs}, ppo8_local + {GUIDE}, conflicts cap {CONFLICT_CAP} on {CAPPED_FAMILY} maps; chosen: "
          + ", ".join(f"{k} {v}" for k, v in chosen.items()))
    rows, best, wins, close = [], {}, {}, {}
    for k, values in GRID.items():
        print(f"\n{k}:\n  {'value':>6s}  Success  conflicts/UAV-step  ReachTicks  "
              + "  ".join(f"Success.{f}" for f in specs) + "  " + "  ".join(f"conflicts.{f}" for f in specs))
        here = []
        for v in values:
            r = seen[tuple(sorted({**chosen, k: v}.items()))]
            row = {"constant": k, "value": v, **{x: y for x, y in r.items() if x != "per_map_success"}}
            here.append((row, r["per_map_success"]))
            ticks = "-" if r["reach_ticks"] is None else f"{r['reach_ticks']:.1f}"
            mark = "  (chosen)" if v == chosen[k] else ""
            print(f"  {v!s:>6}  {r['success']:.4f}   {r['conflicts_per_step']:.5f}            {ticks:>6}  "
                  + "  ".join(f"{r[f'success.{f}']:>{8 + len(f)}.4f}" for f in specs) + "  "
                  + "  ".join(f"{r[f'conflicts.{f}']:>{10 + len(f)}.5f}" for f in specs) + mark)
        rows += [row for row, _ in here]
        top, top_maps = min(here, key=lambda x: _rank(x[0]))
        own, own_maps = next(x for x in here if x[0]["value"] == chosen[k])
        p = paired_permutation_test(top_maps, own_maps) if top is not own else 1.0
        best[k] = {"value": top["value"], "success": round(top["success"], 4),
                   "chosen_success": round(own["success"], 4), "p_best_vs_chosen": round(p, 4)}
        wins[k], close[k] = top["value"] == chosen[k], top["value"] == chosen[k] or p >= 0.05
        verdict = "wins" if wins[k] else ("within noise (p >= 0.05)" if close[k] else "loses (p < 0.05)")
        print(f"  best {top['value']} (Success {top['success']:.4f}, conflicts {top['conflicts_per_step']:.5f}); "
              f"chosen {chosen[k]} {own['success']:.4f}; paired p = {p:.4f}: chosen {verdict}")
    print(json.dumps({"sweep": "navigation", "guide": GUIDE, "maps": n_maps, "families": list(specs),
                      "chosen": chosen, "conflict_cap": {CAPPED_FAMILY: CONFLICT_CAP}, "rows": rows, "best": best,
                      "chosen_wins": wins, "chosen_within_noise": close,
                      "seeds": by_role(tuning=[a.tune_seed])}))
    return 0

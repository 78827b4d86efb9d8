"""The navigation design constants swept on tuning maps (`policy_quality.py --sweep`).

Lookahead L (mission.LOOKAHEAD["local"]), the stall rule m (mission.STALL), the take-off gap
and clearance (takeoff.TakeoffRule) were first chosen on the maps they were then reported on.
Here each is varied alone around the chosen values, the others held, with ppo8_local flying
the GA_ACO planner's routes (the proposed stack), N UAVs from the depot, on tuning maps only
(--tune-seed; the evaluation maps stay unseen). Per value: Success, conflicts per UAV-step and
ReachTicks pooled over the families, and the paired permutation test over maps (same maps,
same random numbers) of its Success against the value with the highest Success. The best
value of each constant, by a rule fixed before the run: among the values whose Success is
not below the highest at p < 0.05, the fewest conflicts, then the fewest ReachTicks.
chosen_wins: the chosen value is the best; chosen_within_noise: its Success is not below the
best's at p < 0.05 (where it loses, it loses on conflicts or ticks).
Last line: JSON {"sweep": "navigation", "chosen", "rows", "best", "chosen_wins",
"chosen_within_noise", "seeds"}.
"""
from __future__ import annotations

import json
import sys

import numpy as np
from tqdm import tqdm

from policy_quality import cell, policy_for
from uav_agent.core.evaluation import run_episodes
from uav_agent.core.takeoff import TakeoffRule
from uav_crowd_common.seeds import by_role
from uav_crowd_eval.stats import paired_permutation_test

GRID = {"lookahead": (1, 2, 3, 4), "stall": (0, 5, 10, 20), "takeoff_gap": (0, 1, 2, 3),
        "takeoff_clearance": (0, 1, 2)}
GUIDE = "GA_ACO"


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


P_NOISE = 0.05


def _pick(here: list) -> tuple:
    """(best row, per-value p vs the top Success): the fewest conflicts, then ticks, among the
    values whose Success is not below the top's at p < P_NOISE."""
    top_row, top_maps = max(here, key=lambda x: (round(x[0]["success"], 6), -x[0]["conflicts_per_step"]))
    p_top = [1.0 if row is top_row else paired_permutation_test(maps, top_maps) for row, maps in here]
    tied = [row for (row, _), p in zip(here, p_top) if p >= P_NOISE]
    best = min(tied, key=lambda r: (round(r["conflicts_per_step"], 6), r["reach_ticks"] or np.inf))
    return best, p_top


def sweep(specs: dict, chosen: dict, a) -> int:
    """Each constant of GRID alone around `chosen`, on the tuning maps of `specs` {family: specs}."""
    configs = {tuple(sorted({**chosen, k: v}.items())) for k, values in GRID.items() for v in values}
    seen = {}
    for key in tqdm(sorted(configs), desc="nav sweep", unit="config", file=sys.stderr):
        seen[key] = _fly(dict(key), specs, a)
    n_maps = len(next(iter(specs.values())))
    print(f"navigation sweep on tuning maps (seed {a.tune_seed}): {n_maps} maps per family "
          f"({', '.join(specs)}), N = {a.n_uavs}, ppo8_local + {GUIDE}; chosen: "
          + ", ".join(f"{k} {v}" for k, v in chosen.items()))
    rows, best, wins, close = [], {}, {}, {}
    for k, values in GRID.items():
        here = []
        for v in values:
            r = seen[tuple(sorted({**chosen, k: v}.items()))]
            here.append(({"constant": k, "value": v, **{x: y for x, y in r.items() if x != "per_map_success"}},
                         r["per_map_success"]))
        pick, p_top = _pick(here)
        print(f"\n{k}:\n  {'value':>6s}  Success  p vs top  conflicts/UAV-step  ReachTicks  "
              + "  ".join(f"Success.{f}" for f in specs) + "  " + "  ".join(f"conflicts.{f}" for f in specs))
        for (row, _), p in zip(here, p_top):
            row["p_success_vs_top"] = round(p, 4)
            ticks = "-" if row["reach_ticks"] is None else f"{row['reach_ticks']:.1f}"
            mark = ("  (chosen)" if row["value"] == chosen[k] else "") + ("  (best)" if row is pick else "")
            print(f"  {row['value']!s:>6}  {row['success']:.4f}  {p:8.4f}  {row['conflicts_per_step']:.5f}"
                  f"            {ticks:>6}  "
                  + "  ".join(f"{row[f'success.{f}']:>{8 + len(f)}.4f}" for f in specs) + "  "
                  + "  ".join(f"{row[f'conflicts.{f}']:>{10 + len(f)}.5f}" for f in specs) + mark)
        rows += [row for row, _ in here]
        (own, own_maps), = [x for x in here if x[0]["value"] == chosen[k]]
        best_maps = next(maps for row, maps in here if row is pick)
        p = 1.0 if pick is own else paired_permutation_test(best_maps, own_maps)
        best[k] = {"value": pick["value"], "success": round(pick["success"], 4),
                   "conflicts_per_step": round(pick["conflicts_per_step"], 5),
                   "chosen_success": round(own["success"], 4),
                   "chosen_conflicts_per_step": round(own["conflicts_per_step"], 5), "p_best_vs_chosen": round(p, 4)}
        wins[k], close[k] = pick is own, pick is own or own["p_success_vs_top"] >= P_NOISE
        verdict = "wins" if wins[k] else ("ties on Success, loses on conflicts or ticks" if close[k]
                                          else f"loses on Success (p vs top {own['p_success_vs_top']:.4f})")
        print(f"  best {pick['value']} (Success {pick['success']:.4f}, conflicts {pick['conflicts_per_step']:.5f}); "
              f"chosen {chosen[k]} (Success {own['success']:.4f}, conflicts {own['conflicts_per_step']:.5f}; "
              f"Success paired p = {p:.4f}): chosen {verdict}")
    print(json.dumps({"sweep": "navigation", "guide": GUIDE, "maps": n_maps, "families": list(specs),
                      "chosen": chosen, "p_noise": P_NOISE, "rows": rows, "best": best,
                      "chosen_wins": wins, "chosen_within_noise": close,
                      "seeds": by_role(tuning=[a.tune_seed])}))
    return 0

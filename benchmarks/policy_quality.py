"""What learning and what planning each contribute to navigation (issue 12, item 6).

Map family x observation mode x method, N UAVs sharing each map (default 5, from the depot),
on evaluation maps (seed EVAL_SEED, uav_crowd_common.seeds: never a training or tuning map); every method flies
the same maps (the runs share their random numbers, so every test is paired, per map):
  rl_only                   the mode's policy alone, steering to the task goal
  rl_ga, rl_aco, rl_ga_aco, rl_astar
                            the policy steering to the planner route's waypoint `lookahead`
                            cells ahead, re-planned when it strays (UavMission)
  greedy_direction          the free move nearest (Euclidean) the goal, from the local window
  greedy_geodesic           argmax of bfs_oracle's BFS progress: the oracle that mode holds
  random                    a uniform action
Modes: `local` (the paper's o_t: a (2R+1)^2 window, nothing beyond it; policy ppo8_local) and
`bfs_oracle` (the edge's BFS progress features; policy ppo8).
Every UAV leaves the depot by the take-off rule (uav_agent.core.takeoff: a slot per UAV,
--takeoff-gap ticks apart, and no UAV in the air within --takeoff-clearance cells) and every
route is flown with UavMission's stall rule (--stall); ReachTicks (arrival tick, ground
holds included) stands beside ReachSteps (moves flown) so the holds' cost is in view. The
rules' own effect: rl_ga_aco with and without them (--takeoff-gap 0 --takeoff-clearance 0
--stall 0) on the same tuning maps (--tune-seed), paired tests (rules.*).
Per cell: Success, ReachSteps, reach ratio (steps / BFS shortest path), Coll (collision
events per step), UAV-UAV conflicts per UAV-step (two UAVs that acted share a cell), each with
a 95% bootstrap CI over maps; "why": the shares of failed UAV episodes that ended in a dead
end (the last 20 moves within 4 cells), ran out of energy still moving, timed out or crashed
(uav_agent.core.evaluation.failure_kinds). Paired sign-flip permutation tests over maps:
rl_ga_aco vs rl_only (the planner's gain) and rl_only vs greedy_direction (what is learned).
Also a lookahead sweep (rl_astar, L = 1, 2, 3) behind the default L on tuning maps, and every
shipped `local` checkpoint (LOCAL_SHIPPED, A4 ones on A4 maps) alone and with A* beside
greedy_direction on the first two families.
Last line: JSON with success.MODE.FAMILY.METHOD, reach_ratio.…, reach_steps.…, reach_ticks.…, coll.…,
conflicts_per_step.…, why.…, p_planner_gain.MODE.FAMILY, planner_gain.…, p_rl_vs_greedy.…,
rl_vs_greedy.…, rules.MODE.FAMILY, lookahead_sweep, checkpoints, targets, seeds (by role).
--sweep runs only the design constants' sweep on tuning maps (nav_sweep.py: L, stall m,
take-off gap and clearance, one at a time around the chosen values).

  python benchmarks/policy_quality.py [--maps 100] [--families random maze rooms serpentine u_trap]
                                      [--modes local bfs_oracle] [--lookahead 2] [--quick]
                                      [--takeoff-gap 2] [--takeoff-clearance 1] [--stall 10]
                                      [--seed EVALUATION] [--tune-seed TUNING] [--out FILE]
  python benchmarks/policy_quality.py --sweep --maps 100 --out docs/results/nav_sweep.txt
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

_ROOT = pathlib.Path(__file__).resolve().parents[1]
for pkg in ("sim_world", "planner_node", "uav_agent", "uav_crowd_common", "uav_crowd_eval"):
    sys.path.insert(0, str(_ROOT / "src" / pkg))

import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from sim_world.core.scenario_io import family_scenario  # noqa: E402
from uav_agent.core.evaluation import (DEPARTURE, FAILURES, held_out_specs, per_map,  # noqa: E402
                                       run_episodes)
from uav_agent.core.mission import LOOKAHEAD, STALL  # noqa: E402
from uav_agent.core.policy import LOCAL_SHIPPED, load_policy  # noqa: E402
from uav_agent.core.takeoff import ALL_AT_ONCE, TakeoffRule  # noqa: E402
from uav_crowd_common.seeds import EVAL_SEED, NAV_SWEEP_SEED, by_role, require_or_exit  # noqa: E402
from uav_crowd_eval.stats import bootstrap_ci, paired_permutation_test  # noqa: E402

from results_out import add_out, run  # noqa: E402

FAMILIES = {"random": "uniform", "maze": "maze", "rooms": "rooms", "serpentine": "serpentine",
            "u_trap": "u_trap"}   # benchmark key -> map family file (data/scenarios/families/)
MODE_POLICY = {"local": "ppo8_local", "bfs_oracle": "ppo8_oracle"}
GUIDED = {"rl_ga": "GA", "rl_aco": "ACO", "rl_ga_aco": "GA_ACO", "rl_astar": "ASTAR"}
BASELINE_METHODS = ("greedy_direction", "greedy_geodesic", "random")
METHODS = ("rl_only", *GUIDED, *BASELINE_METHODS)
TARGETS = {  # (key, comparison, threshold): the targets
    "success.local.random.rl_ga_aco": (">=", 0.97), "success.local.maze.rl_ga_aco": (">=", 0.95),
    "conflicts_per_step.local.random.rl_ga_aco": ("<=", 0.01), "planner_gain.local.maze": (">=", 0.3),
    "p_planner_gain.local.maze": ("<", 0.01), "rl_vs_greedy.local.random": (">=", 0.05)}


def cell(res: dict, n_uavs: int) -> dict:
    """The figures of one (family, mode, method) run: means, per-map CIs, failure shares."""
    succ = per_map(res["success"], n_uavs)
    steps = res["steps"].sum()
    fails = res["failure"][res["failure"] != ""]
    out = {"success": float(res["success"].mean()), "success_ci": bootstrap_ci(succ),
           "reach_steps": float(np.nanmean(res["reach_steps"])) if np.isfinite(res["reach_steps"]).any() else None,
           "reach_ratio": float(np.nanmean(res["reach_ratio"])) if np.isfinite(res["reach_ratio"]).any() else None,
           "reach_ticks": float(np.nanmean(res["reach_ticks"])) if np.isfinite(res["reach_ticks"]).any() else None,
           "coll": float(res["collisions"].sum() / max(steps, 1)),
           "conflicts_per_step": float(res["conflicts"].sum() / max(steps, 1)),
           "replans_per_uav": float(res["replans"].mean()), "failures": int(len(fails)),
           "departure_share": float(res["conflicts_departure"].sum() / max(res["conflicts"].sum(), 1)),
           "why": {k: round(float((fails == k).mean()), 3) for k in FAILURES} if len(fails) else {},
           "per_map_success": succ}
    out["per_map_conflicts"] = per_map(res["conflicts"], n_uavs, np.nansum) / np.maximum(
        per_map(res["steps"], n_uavs, np.nansum), 1)
    out["conflicts_ci"] = ratio_ci(per_map(res["conflicts"], n_uavs, np.nansum), per_map(res["steps"], n_uavs, np.nansum))
    return out


def rules_effect(with_rules: dict, without: dict) -> dict:
    """rl_ga_aco with the take-off and stall rules vs without, on the same maps: paired
    permutation tests over maps of Success and of conflicts per UAV-step."""
    out = {"success": round(with_rules["success"], 5), "success_without": round(without["success"], 5),
           "conflicts_per_step": round(with_rules["conflicts_per_step"], 5),
           "conflicts_per_step_without": round(without["conflicts_per_step"], 5),
           "reach_steps": with_rules["reach_steps"], "reach_steps_without": without["reach_steps"],
           "reach_ticks": with_rules["reach_ticks"], "reach_ticks_without": without["reach_ticks"]}
    out["p_success"] = paired_permutation_test(with_rules["per_map_success"], without["per_map_success"])
    out["p_conflicts"] = paired_permutation_test(with_rules["per_map_conflicts"], without["per_map_conflicts"])
    return out


def ratio_ci(num: np.ndarray, den: np.ndarray, n_boot: int = 2000, seed: int = 0) -> tuple:
    """95% bootstrap CI of sum(num) / sum(den), resampling maps (a rate per UAV-step)."""
    idx = np.random.default_rng(seed).integers(0, len(num), (n_boot, len(num)))
    ratios = num[idx].sum(axis=1) / np.maximum(den[idx].sum(axis=1), 1)
    lo, hi = np.quantile(ratios, [0.025, 0.975])
    return float(lo), float(hi)


def policy_for(method: str, mode: str):
    if method in BASELINE_METHODS:
        return load_policy(method, action_set=8)
    return load_policy(MODE_POLICY[mode])


def fmt_ci(v, ci) -> str:
    return f"{v:.3f} [{ci[0]:.3f}, {ci[1]:.3f}]"


def why_text(c: dict) -> str:
    if not c["failures"]:
        return "no failures"
    return ", ".join(f"{k} {v:.0%}" for k, v in c["why"].items() if v) + f" of {c['failures']} failed"


def why_missed(key: str, cells: dict) -> str:
    """What the data say about a missed target (the figures behind it, not a canned reason)."""
    mode, f = key.split(".")[1:3]
    get = lambda m: cells[f, mode, m]  # noqa: E731
    if key.startswith("success."):
        return f"rl_ga_aco failures: {why_text(get('rl_ga_aco'))}"
    if key.startswith("conflicts"):
        c, geo = get("rl_ga_aco"), get("greedy_geodesic")
        return (f"{c['departure_share']:.0%} of its conflicts fall in the UAVs' first {DEPARTURE} moves "
                f"(the N UAVs start on the N cells nearest the depot); shortest paths (greedy_geodesic) have "
                f"{geo['conflicts_per_step']:.3f} per UAV-step")
    if "planner_gain" in key:
        return (f"rl_only {get('rl_only')['success']:.3f} ({why_text(get('rl_only'))}), "
                f"rl_ga_aco {get('rl_ga_aco')['success']:.3f}, {len(get('rl_only')['per_map_success'])} maps")
    return (f"rl_only {get('rl_only')['success']:.3f} vs greedy_direction {get('greedy_direction')['success']:.3f}: "
            f"greedy's failures: {why_text(get('greedy_direction'))}")


def check(key: str, value, cmp: str, threshold: float) -> bool:
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return False
    return value >= threshold if cmp == ">=" else (value <= threshold if cmp == "<=" else value < threshold)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--maps", type=int, default=100, help="held-out maps per family")
    p.add_argument("--n-uavs", type=int, default=5)
    p.add_argument("--families", nargs="+", default=list(FAMILIES), choices=list(FAMILIES))
    p.add_argument("--modes", nargs="+", default=list(MODE_POLICY), choices=list(MODE_POLICY))
    p.add_argument("--lookahead", type=int, default=LOOKAHEAD["local"], help="waypoint cells ahead (see the sweep)")
    p.add_argument("--budget-s", type=float, default=0.2, help="planner time budget per plan")
    p.add_argument("--seed", type=int, default=EVAL_SEED, help="evaluation seed of the tables")
    p.add_argument("--tune-seed", type=int, default=NAV_SWEEP_SEED,
                   help="tuning seed of the lookahead sweep, the rules line and --sweep")
    p.add_argument("--sweep", action="store_true",
                   help="only the design constants' sweep (L, stall, take-off gap, clearance) on tuning maps")
    add_out(p)
    p.add_argument("--quick", action="store_true", help="20 maps, families random and maze")
    p.add_argument("--takeoff-gap", type=int, default=TakeoffRule().gap, help="ticks between take-off slots")
    p.add_argument("--takeoff-clearance", type=int, default=TakeoffRule().clearance,
                   help="cells around a UAV free of UAVs in the air before it takes off (0: no check)")
    p.add_argument("--stall", type=int, default=STALL, help="UavMission stall m (0: never)")
    a = p.parse_args(argv)
    try:
        rule = TakeoffRule(a.takeoff_gap, a.takeoff_clearance)
    except ValueError as e:
        p.error(str(e))
    if a.stall < 0:
        p.error(f"--stall: must be >= 0, got {a.stall}")
    stall = a.stall or None
    require_or_exit("policy_quality", "tuning", [a.tune_seed], "--tune-seed")
    if a.quick:
        a.maps, a.families = 20, ["random", "maze"]
    if a.sweep:
        from nav_sweep import sweep
        chosen = {"lookahead": a.lookahead, "stall": a.stall, "takeoff_gap": rule.gap,
                  "takeoff_clearance": rule.clearance}
        fams = [f for f in a.families if f in ("random", "maze")] or a.families[:1]
        return run(a.out, lambda: sweep({f: tuning_specs(f, a) for f in fams}, chosen, a), argv)
    require_or_exit("policy_quality", "evaluation", [a.seed], "--seed")
    return run(a.out, lambda: report(a, rule, stall), argv)


def tuning_specs(f: str, a) -> list:
    return held_out_specs(family_scenario(FAMILIES[f]).replace(n_uavs=a.n_uavs, action_set=8), a.maps, a.tune_seed)


def report(a, rule, stall) -> int:
    fly = lambda pol, sp, guide, lookahead: run_episodes(pol, sp, guide, lookahead, a.budget_s, rule, stall)  # noqa: E731
    specs = {f: held_out_specs(family_scenario(FAMILIES[f]).replace(n_uavs=a.n_uavs, action_set=8), a.maps, a.seed)
             for f in a.families}
    print(f"{a.maps} evaluation maps per family (seed {a.seed}; tuning seed {a.tune_seed}), N = {a.n_uavs} UAVs from the depot, A8, "
          f"lookahead {a.lookahead}, planner budget {a.budget_s} s, take-off gap {rule.gap} clearance "
          f"{rule.clearance}, stall {stall}")
    out = {k: {} for k in ("success", "reach_ratio", "reach_steps", "reach_ticks", "coll", "conflicts_per_step",
                           "why", "p_planner_gain", "planner_gain", "p_rl_vs_greedy", "rl_vs_greedy", "rules")}
    cells = {}
    jobs = [(f, m, x) for f in a.families for m in a.modes for x in METHODS]
    bar = tqdm(jobs, desc="policy_quality", unit="run", file=sys.stderr, dynamic_ncols=True)
    t0 = time.perf_counter()
    for f, mode, method in bar:
        bar.set_postfix_str(f"{f}/{mode}/{method}")
        res = fly(policy_for(method, mode), specs[f], GUIDED.get(method), a.lookahead)
        c = cells[f, mode, method] = cell(res, a.n_uavs)
        key = f"{mode}.{f}.{method}"
        for k in ("success", "reach_ratio", "reach_steps", "reach_ticks", "coll", "conflicts_per_step"):
            v = c[k]
            out[k][key] = None if v is None else round(v, 5)
        out["why"][key] = c["why"]
    bar.close()
    for f in a.families:
        print(f"\n{f} ({FAMILIES[f]} family)")
        for mode in a.modes:
            print(f"  {mode} (policy {MODE_POLICY[mode]})")
            print(f"    {'method':17s} {'Success [95% CI]':24s} {'ReachSteps':>10s} {'Ticks':>6s} {'ratio':>6s} {'Coll':>7s} "
                  f"{'conflicts/UAV-step [CI]':>28s} replans  why (failures)")
            for method in METHODS:
                c = cells[f, mode, method]
                rs = "-" if c["reach_steps"] is None else f"{c['reach_steps']:.1f}"
                rr = "-" if c["reach_ratio"] is None else f"{c['reach_ratio']:.3f}"
                rt = "-" if c["reach_ticks"] is None else f"{c['reach_ticks']:.1f}"
                print(f"    {method:17s} {fmt_ci(c['success'], c['success_ci']):24s} {rs:>10s} {rt:>6s} {rr:>6s} "
                      f"{c['coll']:7.4f} {fmt_ci(c['conflicts_per_step'], c['conflicts_ci']):>28s} "
                      f"{c['replans_per_uav']:7.3f}  {why_text(c)}")
            key = f"{mode}.{f}"
            guided, alone = cells[f, mode, "rl_ga_aco"], cells[f, mode, "rl_only"]
            greedy = cells[f, mode, "greedy_direction"]
            out["planner_gain"][key] = round(guided["success"] - alone["success"], 5)
            out["p_planner_gain"][key] = paired_permutation_test(guided["per_map_success"], alone["per_map_success"])
            out["rl_vs_greedy"][key] = round(alone["success"] - greedy["success"], 5)
            out["p_rl_vs_greedy"][key] = paired_permutation_test(alone["per_map_success"], greedy["per_map_success"])
            print(f"    planner gain (rl_ga_aco - rl_only) {out['planner_gain'][key]:+.3f}, paired p = "
                  f"{out['p_planner_gain'][key]:.4f}; learned (rl_only - greedy_direction) "
                  f"{out['rl_vs_greedy'][key]:+.3f}, paired p = {out['p_rl_vs_greedy'][key]:.4f}")
            if mode == "local" and f in ("random", "maze") and (rule != ALL_AT_ONCE or stall):
                tune = tuning_specs(f, a)
                ruled = cell(fly(policy_for("rl_ga_aco", mode), tune, "GA_ACO", a.lookahead), a.n_uavs)
                bare = cell(run_episodes(policy_for("rl_ga_aco", mode), tune, "GA_ACO", a.lookahead,
                                         a.budget_s, ALL_AT_ONCE, None), a.n_uavs)
                r = out["rules"][key] = rules_effect(ruled, bare)
                print(f"    rules (take-off + stall) on rl_ga_aco, tuning maps (seed {a.tune_seed}): Success {r['success_without']:.3f} -> "
                      f"{r['success']:.3f} (paired p = {r['p_success']:.4f}), conflicts/UAV-step "
                      f"{r['conflicts_per_step_without']:.4f} -> {r['conflicts_per_step']:.4f} (paired p = "
                      f"{r['p_conflicts']:.4f}), ReachSteps {r['reach_steps_without']:.1f} -> "
                      f"{r['reach_steps']:.1f}, ReachTicks {r['reach_ticks_without']:.1f} -> {r['reach_ticks']:.1f}")
    sweep_family = "maze" if "maze" in a.families else a.families[0]
    if "local" in a.modes:
        out["lookahead_sweep"] = {}
        tune = tuning_specs(sweep_family, a)
        for lookahead in (1, 2, 3):
            res = fly(load_policy(MODE_POLICY["local"]), tune, "ASTAR", lookahead)
            c = cell(res, a.n_uavs)
            out["lookahead_sweep"][f"local.{sweep_family}.rl_astar.L{lookahead}"] = round(c["success"], 4)
            print(f"  lookahead sweep on tuning maps (seed {a.tune_seed}), local {sweep_family} rl_astar L={lookahead}: success "
                  f"{fmt_ci(c['success'], c['success_ci'])}, {why_text(c)}")
    out["checkpoints"] = {}
    for f in a.families[:2]:
        for name in (*LOCAL_SHIPPED, "greedy_direction"):
            for action_set in ((4, 8) if name == "greedy_direction" else (4 if "4" in name else 8,)):
                pol = load_policy(name, action_set=action_set)
                sp = held_out_specs(family_scenario(FAMILIES[f]).replace(n_uavs=a.n_uavs, action_set=action_set),
                                    a.maps, a.seed)
                row = {}
                for label, guide in (("rl_only", None), ("rl_astar", "ASTAR")):
                    c = cell(fly(pol, sp, guide, a.lookahead), a.n_uavs)
                    row[label] = round(c["success"], 4)
                    row[f"{label}_why"] = c["why"]
                out["checkpoints"][f"{f}.A{action_set}.{name}"] = row
                print(f"  checkpoint {name:16s} {f:8s} A{action_set}: success alone {row['rl_only']:.3f}, "
                      f"with A* {row['rl_astar']:.3f}")
    print(f"\ntargets ({time.perf_counter() - t0:.0f} s):")
    flat = {f"{k}.{sub}": v for k, d in out.items() if isinstance(d, dict) for sub, v in d.items()}
    out["targets"] = {}
    for key, (cmp, threshold) in TARGETS.items():
        if key not in flat:
            continue
        met = check(key, flat[key], cmp, threshold)
        out["targets"][key] = {"value": flat[key], "target": f"{cmp} {threshold}", "met": met}
        hint = "" if met else f"  (why, from the data: {why_missed(key, cells)})"
        print(f"  {key} = {flat[key]} (target {cmp} {threshold}): {'MET' if met else 'MISSED'}{hint}")
    out["seeds"] = by_role(evaluation=[a.seed], tuning=[a.tune_seed])
    print(json.dumps(out, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())

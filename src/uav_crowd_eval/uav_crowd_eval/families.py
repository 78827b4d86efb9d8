"""Per-map-family ablation (issue 12): what learning and what planning each contribute.

The whole system (crowd dispatch, incentives, the runner's lockstep) on every map family of
sim_world (data/scenarios/families/), without a route (RL only) and with the full system's
GA_ACO route, flown by three navigators:
  ppo8_local        the learned policy on the paper's o_t window (the default); the route is
                    all it knows of the map beyond its window (lookahead 2)
  greedy_direction  the hand-written myopic rule on the same window and the same routes
  ppo8_oracle       a labelled reference: it reads the whole-map BFS progress (an oracle)
Every row of a family flies the same episodes (same seeds and indices: common random
numbers), so the tests are paired sign-flip permutation tests on per-episode Success: each row
against the full system of its navigator (what the route adds), and the learned policy
against the rule on the same routes (what learning adds).
"""
from __future__ import annotations

import csv
from dataclasses import replace

from sim_world.core.map_families import FAMILIES
from sim_world.core.scenario_io import family_scenario

from uav_agent.core.mission import LOOKAHEAD

from .methods import ALIASES, get_method
from .runner import resolve_policy, run_batch
from .stats import paired_permutation_test, summarize

FAMILY_METHODS = ("rl_only", "full")
# navigator -> (policy, lookahead, observation mode); the first is the learned one, the second
# the rule it is tested against, the last the oracle reference
NAVIGATORS = {"ppo8_local": ("ppo8_local", LOOKAHEAD["local"], "local"),
              "greedy_direction": ("greedy_direction", LOOKAHEAD["local"], "local"),
              "ppo8_oracle": ("ppo8_oracle", LOOKAHEAD["bfs_oracle"], "bfs_oracle")}
LEARNED, RULE = "ppo8_local", "greedy_direction"
METRICS = (("Success", "success"), ("ReachSteps", "reach_steps"), ("Coll(event/step)", "coll_per_step"))
COLUMNS = ("family", "navigator", "method", "episodes") + tuple(
    f"{name} {part}" for name, _ in METRICS for part in ("mean", "ci_low", "ci_high")) + (
    "p_vs_full", "learned_minus_rule", "p_learned_vs_rule")


def method_for(method: str, navigator: str):
    """The ablation variant `method` flown by the navigator's policy and lookahead."""
    policy, lookahead, mode = NAVIGATORS[navigator]
    return replace(get_method(ALIASES.get(method, method)), name=method, policy=policy, lookahead=lookahead,
                   obs_mode=mode)


def run_family_ablation(seeds, episodes: int, policies=None, progress=None, families=FAMILIES) -> list:
    """One row per (family, navigator, method): {family, navigator, method, episodes, stats,
    p_vs_full, learned_minus_rule, p_learned_vs_rule (the learned navigator's rows only)}.
    policies: optional {policy name: Policy} replacing the shipped checkpoints."""
    policies = policies or {}
    rows = []
    for family in families:
        scenario = family_scenario(family)
        per = {}
        for nav in NAVIGATORS:
            for method in FAMILY_METHODS:
                cfg = method_for(method, nav)
                policy = resolve_policy(policies.get(cfg.policy, cfg.policy))
                per[nav, method] = [r.metrics for seed in seeds
                                    for r in run_batch(scenario, seed, range(episodes), cfg, policy)]
                if progress is not None:
                    progress.update(len(seeds) * episodes)
        success = {key: [m.success for m in ms] for key, ms in per.items()}
        for nav in NAVIGATORS:
            for method in FAMILY_METHODS:
                ms = per[nav, method]
                stats = {name: summarize([getattr(m, attr) for m in ms]) for name, attr in METRICS}
                full = success[nav, "full"]
                row = {"family": family, "navigator": nav, "method": method, "episodes": len(ms), "stats": stats,
                       "p_vs_full": None if method == "full" else paired_permutation_test(success[nav, method], full),
                       "learned_minus_rule": None, "p_learned_vs_rule": None}
                if nav == LEARNED:
                    mine, rule = success[nav, method], success[RULE, method]
                    row["learned_minus_rule"] = (sum(mine) - sum(rule)) / len(mine)
                    row["p_learned_vs_rule"] = paired_permutation_test(mine, rule)
                rows.append(row)
    return rows


def _cell(st: dict, digits: int = 3) -> str:
    if st["mean"] is None:
        return "–"
    return f"{st['mean']:.{digits}f} [{st['ci_low']:.{digits}f}, {st['ci_high']:.{digits}f}]"


def family_markdown(rows: list, seeds, episodes: int) -> str:
    lines = ["## Ablation per map family: what the route and what learning add", "",
             f"The whole system on each map family, seeds {', '.join(map(str, seeds))} (held out) x "
             f"{episodes} episodes; mean [95% bootstrap CI]. Navigators: ppo8_local (learned, the paper's o_t "
             "window), greedy_direction (the hand-written rule, the same window and routes), ppo8_oracle (a "
             "labelled reference: it reads the whole-map BFS progress). Paired sign-flip permutation tests of "
             "per-episode Success over (seed, episode) pairs (the rows share their episodes): p vs full is "
             "each row against its navigator's full system; learned − rule and its p compare ppo8_local "
             "with greedy_direction flying the same routes (unadjusted; one test per family and route).", "",
             "| family | navigator | method | Success | ReachSteps | Coll(event/step) | p vs full | "
             "learned − rule | p learned vs rule |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        s = r["stats"]
        p = "–" if r["p_vs_full"] is None else f"{r['p_vs_full']:.4f}"
        d = "–" if r["learned_minus_rule"] is None else f"{r['learned_minus_rule']:+.3f}"
        q = "–" if r["p_learned_vs_rule"] is None else f"{r['p_learned_vs_rule']:.4f}"
        nav = r["navigator"] + (" (reference)" if NAVIGATORS[r["navigator"]][2] == "bfs_oracle" else "")
        lines.append(f"| {r['family']} | {nav} | {r['method']} | {_cell(s['Success'])} | "
                     f"{_cell(s['ReachSteps'], 1)} | {_cell(s['Coll(event/step)'], 4)} | {p} | {d} | {q} |")
    return "\n".join(lines) + "\n"


def write_family_csv(path, rows: list) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(COLUMNS)
        for r in rows:
            vals = [r["stats"][name][part] for name, _ in METRICS for part in ("mean", "ci_low", "ci_high")]
            w.writerow([r["family"], r["navigator"], r["method"], r["episodes"], *vals]
                       + ["" if r[k] is None else r[k] for k in ("p_vs_full", "learned_minus_rule", "p_learned_vs_rule")])

"""Per-map-family ablation (issue 12): what learning and what planning each contribute.

The whole system (crowd dispatch, incentives, the runner's lockstep) on every map family of
sim_world (data/scenarios/families/), in both observation modes, with the ablation's route
choices: RL only, RL+GA, RL+ACO and the full system (GA_ACO). Modes:
  bfs_oracle  ppo8, lookahead 3: the edge hands the BFS progress over (an oracle)
  local         ppo8_local, lookahead 2: the paper's o_t window; the route is all it knows
                of the map beyond it (lookahead 2: benchmarks/policy_quality.py's sweep)
Every row of a (family, mode) flies the same episodes (same seeds and indices: common random
numbers), so each is tested against the full system by a paired sign-flip permutation test
on per-episode Success.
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

FAMILY_METHODS = ("rl_only", "rl_ga", "rl_aco", "full")
MODES = {"bfs_oracle": ("ppo8_oracle", LOOKAHEAD["bfs_oracle"]), "local": ("ppo8_local", LOOKAHEAD["local"])}
METRICS = (("Success", "success"), ("ReachSteps", "reach_steps"), ("Coll(event/step)", "coll_per_step"))
COLUMNS = ("family", "mode", "method", "episodes") + tuple(
    f"{name} {part}" for name, _ in METRICS for part in ("mean", "ci_low", "ci_high")) + ("p_vs_full",)


def method_for(method: str, mode: str):
    """The ablation variant `method` flown by the mode's policy and lookahead."""
    policy, lookahead = MODES[mode]
    return replace(get_method(ALIASES.get(method, method)), name=method, policy=policy, lookahead=lookahead)


def run_family_ablation(seeds, episodes: int, policies=None, progress=None, families=FAMILIES) -> list:
    """One row per (family, mode, method): {family, mode, method, episodes, stats, p_vs_full}.
    policies: optional {policy name: Policy} replacing the shipped checkpoints."""
    policies = policies or {}
    rows = []
    for family in families:
        scenario = family_scenario(family)
        for mode in MODES:
            per = {}
            for method in FAMILY_METHODS:
                cfg = method_for(method, mode)
                policy = resolve_policy(policies.get(cfg.policy, cfg.policy))
                per[method] = [r.metrics for seed in seeds for r in run_batch(scenario, seed, range(episodes), cfg, policy)]
                if progress is not None:
                    progress.update(len(seeds) * episodes)
            full = [m.success for m in per["full"]]
            for method, ms in per.items():
                stats = {name: summarize([getattr(m, attr) for m in ms]) for name, attr in METRICS}
                p = None if method == "full" else paired_permutation_test([m.success for m in ms], full)
                rows.append({"family": family, "mode": mode, "method": method, "episodes": len(ms),
                             "stats": stats, "p_vs_full": p})
    return rows


def _cell(st: dict, digits: int = 3) -> str:
    if st["mean"] is None:
        return "–"
    return f"{st['mean']:.{digits}f} [{st['ci_low']:.{digits}f}, {st['ci_high']:.{digits}f}]"


def family_markdown(rows: list, seeds, episodes: int) -> str:
    lines = ["## Ablation per map family (issue 12)", "",
             f"The whole system on each map family, seeds {', '.join(map(str, seeds))} (held out: above "
             f"every training seed) x {episodes} episodes; mean [95% bootstrap CI]; p: paired sign-flip "
             "permutation test of per-episode Success against the full system of the same family and mode "
             "(the rows share their episodes). bfs_oracle: ppo8, which reads the BFS progress (an oracle); "
             "local: ppo8_local, the paper's o_t window.", "",
             "| family | mode | method | Success | ReachSteps | Coll(event/step) | p vs full |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        s = r["stats"]
        p = "–" if r["p_vs_full"] is None else f"{r['p_vs_full']:.4f}"
        lines.append(f"| {r['family']} | {r['mode']} | {r['method']} | {_cell(s['Success'])} | "
                     f"{_cell(s['ReachSteps'], 1)} | {_cell(s['Coll(event/step)'], 4)} | {p} |")
    return "\n".join(lines) + "\n"


def write_family_csv(path, rows: list) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(COLUMNS)
        for r in rows:
            vals = [r["stats"][name][part] for name, _ in METRICS for part in ("mean", "ci_low", "ci_high")]
            w.writerow([r["family"], r["mode"], r["method"], r["episodes"], *vals,
                        "" if r["p_vs_full"] is None else r["p_vs_full"]])

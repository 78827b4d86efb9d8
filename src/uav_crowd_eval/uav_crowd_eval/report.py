"""results/RESULTS.md: definitions (from the metrics module), each of our tables beside the
paper's published values, and one sentence on each difference."""
from __future__ import annotations

import edge_orchestrator.core.metrics as metrics_module
from edge_orchestrator.core.incentives import IncentiveParams

from . import runner
from .methods import METHODS
from .paper_values import paper_value
from .tables import SHOWN, TITLES, fmt, markdown, paper_markdown

# why a metric of ours differs from the paper's, by direction
WHY = {
    ("Success", "higher"): "our policies reach the goal cell and every task is dispatched at t = 0, "
                           "while the paper's episodes mostly time out at T_max",
    ("Success", "lower"): "undelivered tasks here are failed deliveries of unreliable UAVs, tasks whose "
                          "re-dispatch budget was spent, or tasks of UAVs that dropped out",
    ("Utility", "higher"): "U = V_task - λ_col·C_col - λ_pay·P with our task values (1-10 each, 3 tasks) "
                           "and few collisions; the paper does not give its V_task scale",
    ("Utility", "lower"): "U = V_task - λ_col·C_col - λ_pay·P with our task values (1-10 each, 3 tasks); "
                          "the paper's V_task scale (U up to ~390) is not reported, so levels are not comparable",
    ("Payment", "higher"): "P sums R_i = R_base + α·tanh(C_i) + β·rep_i over settlements (R_base 1, α 1, β 0.5)",
    ("Payment", "lower"): "P sums R_i = R_base + α·tanh(C_i) + β·rep_i (R_base 1, α 1, β 0.5) over about 3 "
                          "settlements; the paper's constants giving P ~ 80-200 are not reported",
    ("Gini", "higher"): "few participants per episode (about 3) make a single failure or collision "
                        "dominate the spread of R_i",
    ("Gini", "lower"): "R_base carries most of each R_i and nearly every participant succeeds, so "
                       "payments are close to equal",
    ("Coll(event/step)", "higher"): "unreliable UAVs' random actions bump into obstacles (collision mode bounce)",
    ("Coll(event/step)", "lower"): "the policy's observation holds blocked-neighbour and geodesic-progress "
                                   "features, so it rarely tries to enter an obstacle",
    ("ReachSteps", "higher"): "an undelivered task counts T_max, which raises the mean",
    ("ReachSteps", "lower"): "tasks are flown on short geodesic routes from t = 0 and the episode ends "
                             "when every task settles; the paper's 200.0 is its timeout saturation",
    ("EnergyLeft", "higher"): "a flight of 5-20 moves drains a small share of a 60-150-move battery",
    ("EnergyLeft", "lower"): "long flights and detours drain the battery",
}


def _sentence(table: str, row, metric: str) -> str | None:
    pv = paper_value(table, row.key, metric)
    s = row.stats[metric]
    if pv is None:
        return None
    if s["n"] == 0:
        return f"{metric}: the paper prints {fmt(pv[0], metric)} but it is not applicable here."
    ours = s["mean"]
    inside = s["ci_low"] - 1e-12 <= pv[0] <= s["ci_high"] + 1e-12
    if inside:
        return (f"{metric}: ours {fmt(ours, metric)} vs the paper's {fmt(pv[0], metric)}, "
                f"inside our 95% CI, so no difference is shown.")
    way = "higher" if ours > pv[0] else "lower"
    return (f"{metric}: ours {fmt(ours, metric)} is {way} than the paper's {fmt(pv[0], metric)} "
            f"(our 95% CI [{fmt(s['ci_low'], metric)}, {fmt(s['ci_high'], metric)}]) because "
            f"{WHY[(metric, way)]}.")


def differences(table: str, rows: list) -> str:
    out = []
    for r in rows:
        sents = [x for m in SHOWN[table] if (x := _sentence(table, r, m))]
        if sents:
            out.append(f"- **{r.setting}, {r.label}**: " + " ".join(sents))
    return "\n".join(out) + "\n" if out else "- The paper prints no numbers for this table.\n"


def definitions(scenario_cfg, seeds, episodes: int) -> str:
    ip = IncentiveParams()
    lines = ["## Definitions", "",
             "All metrics come from `edge_orchestrator/core/metrics.py` (the one metrics module); "
             "its definitions, verbatim:", "", "```", metrics_module.__doc__.strip(), "```", "",
             f"- Success with several tasks: each episode has n_tasks = {scenario_cfg.n_tasks} tasks; "
             "Success is the fraction of them delivered (a task is delivered only on arrival with a "
             "successful delivery), then averaged over episodes.",
             "- C_col = the number of collision events in the episode (Table 3: sum over t of "
             "1[collision at t], counted by the world over every UAV), so C_col = C_evt x UAV-steps flown.",
             f"- λ_col = {ip.lambda_col}, λ_pay = {ip.lambda_pay} (IncentiveParams defaults); "
             f"payment constants R_base = {ip.r_base}, α = {ip.alpha}, β = {ip.beta}, σ = {ip.sigma}, "
             f"reliability rate η = {ip.eta}.",
             "- Payment and Gini are not applicable (–) to the centralized baselines (P = 0 by construction).",
             f"- Statistics: mean ± sample std (ddof 1) over episodes, all seeds pooled (seeds {list(seeds)}, "
             f"{episodes} episodes each); 95% percentile bootstrap CI of the mean (2000 resamples, seeded); "
             "Welch's two-sided t-test (own implementation, no scipy) and a 2000-permutation test "
             "against the reference row.", "",
             "### Scenario", "", "```", str({k: v for k, v in scenario_cfg.to_dict().items()
                                              if k not in ("profiles", "tasks")}),
             "profiles: " + str(scenario_cfg.to_dict()["profiles"]),
             "tasks: " + str(scenario_cfg.to_dict()["tasks"]), "```", "",
             "### Methods", "", "| name | label | mode | policy | planner | gating | re-dispatch after failure |",
             "|---|---|---|---|---|---|---|"]
    for m in METHODS.values():
        lines.append(f"| {m.name} | {m.label} | {m.mode} | {m.policy} | {m.planner or '–'} | "
                     f"{m.gating if m.mode == 'crowd' else '–'} | {m.redispatch_failed} |")
    lines += ["", "### Episode protocol (uav_crowd_eval/runner.py)", "", "```", runner.__doc__.strip(), "```", ""]
    return "\n".join(lines)


def results_md(tables: dict, scenario_cfg, seeds, episodes: int, wall_s: float, notes: list) -> str:
    parts = ["# Results: our Section 5 beside the paper's", "",
             f"Generated by `python -m uav_crowd_eval.cli` (seeds {list(seeds)}, {episodes} episodes "
             f"per seed per row, wall time {wall_s:.1f} s). Per-episode logs: `episodes/*.csv`; "
             "tables as CSV: `table*.csv`, `ablation.csv`; figures: `fig*.png`; `summary.json`.", ""]
    if notes:
        parts += ["## Notes", ""] + [f"- {n}" for n in notes] + [""]
    for t in ("table5", "table6", "table7", "table8", "ablation"):
        parts += [f"## {TITLES[t]}", "", "Ours (mean ± std [95% CI]):", "", markdown(t, tables[t]),
                  "Paper:", "", paper_markdown(t, tables[t]), "Differences:", "", differences(t, tables[t])]
    parts.append(definitions(scenario_cfg, seeds, episodes))
    return "\n".join(parts)


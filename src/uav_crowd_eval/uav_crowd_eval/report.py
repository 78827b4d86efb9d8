"""results/RESULTS.md: definitions (from the metrics module), each of our tables with every
row's measured difference from its reference and what that difference is made of (the
decompositions of uav_crowd_eval.causes, per unit), and the paper's published values beside
ours: our CI and whether the paper's value lies inside it. The known differences of setting
are one document, docs/paper_differences.md; nothing here is chosen from canned text."""
from __future__ import annotations

import edge_orchestrator.core.metrics as metrics_module
from edge_orchestrator.core.incentives import IncentiveParams

from . import causes, runner
from .methods import METHODS
from .paper_values import paper_value
from .stats import N_BOOT
from .tables import TABLE_N_PERM, fmt, fmt_diff, fmt_p, markdown

PAPER_DIFFERENCES = "docs/paper_differences.md"
PAPER_DIFFERENCES_LINK = f"[{PAPER_DIFFERENCES}](../paper_differences.md)"   # from docs/results/
DECOMPOSED = ("Success", "Utility", "ReachSteps")
TOP_PARTS = 3     # the largest parts named per difference
TINY = 1e-12


def _part_text(metric: str, p: dict, runs: int) -> str:
    name = causes.NAMES[p["part"]]
    if p["part"] in causes.COUNTED:
        return f"{name} {fmt_diff(p['diff'], metric)} ({p['row']:.0f} vs {p['ref']:.0f} tasks lost in {runs} episodes)"
    return f"{name} {fmt_diff(p['diff'], metric)} ({fmt(p['row'], metric)} vs {fmt(p['ref'], metric)})"


def difference_text(row) -> str:
    """One row's measured differences from its reference: Success, Utility and ReachSteps, each
    with its CI, Holm-adjusted p and its largest parts (causes.PARTS), with their numbers."""
    out = []
    for metric in DECOMPOSED:
        if row.cmp.get(metric) is None:
            continue
        text, zero = _cmp_text(row, metric), fmt_diff(0.0, metric)
        parts = [p for p in row.parts.get(metric, []) if fmt_diff(p["diff"], metric) != zero]
        if row.parts.get(metric):
            text += (": no part differs" if not parts else
                     ": of it, " + ", ".join(_part_text(metric, p, row.parts["runs"]) for p in parts[:TOP_PARTS]))
        rec = row.parts.get("recovered") if metric == "Success" else None
        if rec and (rec["row"] or rec["ref"]):
            text += f"; delivered after a re-dispatch: {rec['row']:.0f} vs {rec['ref']:.0f} tasks"
        out.append(text)
    return ". ".join(out) + "." if out else ""


def differences(rows: list) -> str:
    ref_label = {r.key: r.label for r in rows}
    out = [f"- **{r.setting}, {r.label} − {ref_label[r.ref]}**: {text}" for r in rows
           if r.ref is not None and (text := difference_text(r))]
    return "\n".join(out) + "\n" if out else "- No row is compared in this table.\n"


def _paper_cell(table: str, row, metric: str) -> str:
    pv, s = paper_value(table, row.key, metric), row.stats[metric]
    if pv is None:
        return "–"
    text = fmt(pv[0], metric) + ("" if pv[1] is None else f" ± {fmt(pv[1], metric)}")
    if s["n"] == 0:
        return text + " (ours not applicable)"
    inside = s["ci_low"] - TINY <= pv[0] <= s["ci_high"] + TINY
    return text + (" (inside our CI)" if inside else " (outside our CI)")


def paper_beside(table: str, rows: list) -> str:
    """The paper's values for the same rows, each marked inside or outside our 95% CI (our
    means and CIs: the table above)."""
    shown = rows[0].layout.shown
    if not any(paper_value(table, r.key, m) for r in rows for m in shown):
        return "The paper prints no numbers for this table.\n"
    lines = ["| Setting | Method | " + " | ".join(shown) + " |", "|" + "---|" * (len(shown) + 2)]
    lines += [f"| {r.setting} | {r.label} | " + " | ".join(_paper_cell(table, r, m) for m in shown) + " |"
              for r in rows]
    return "\n".join(lines) + "\n"


def _cmp_text(row, metric: str) -> str:
    c = row.cmp.get(metric)
    if c is None:
        return f"{metric} not compared"
    return (f"{metric} {fmt_diff(c['diff'], metric)} [{fmt_diff(c['ci_low'], metric)}, "
            f"{fmt_diff(c['ci_high'], metric)}], Holm p {fmt_p(c.get('p_holm'))}")


def _last_setting(rows: list) -> list:
    """The rows of a table's last setting (its harshest stress level)."""
    last = rows[-1].setting
    return [r for r in rows if r.setting == last]


def measured_notes(tables: dict) -> list:
    """Notes computed from the tables: re-dispatch where a row's rule differs from its
    reference's, dropout losses at the highest p_drop, and each ablation variant against the
    full system."""
    notes = []
    for table in ("table6", "table7"):
        rows = tables.get(table, [])
        if not rows:
            continue
        by_key = {r.key: r for r in rows}
        for r in _last_setting(rows):
            ref = by_key.get(r.ref)
            rec, mine = r.parts.get("recovered"), METHODS.get(r.method)
            if ref is None or not rec or mine is None or METHODS.get(ref.method) is None:
                continue
            name = rows[0].layout.title.split(":")[0]
            if mine.redispatch_failed != METHODS[ref.method].redispatch_failed and rec["row"] != rec["ref"]:
                notes.append(f"{name} at {r.setting}: {ref.label} re-dispatches a task after a failed delivery"
                             f"{'' if METHODS[ref.method].redispatch_failed else ' not'}, {r.label}"
                             f"{'' if mine.redispatch_failed else ' not'}: tasks delivered after a re-dispatch "
                             f"{rec['ref']:.0f} vs {rec['row']:.0f} in {r.parts['runs']} episodes, so "
                             f"{r.label} − {ref.label} ({_cmp_text(r, 'Success')}) holds a rule difference.")
        if table == "table7":
            lost = {}
            for r in _last_setting(rows):
                drop = next((p for p in r.parts.get("Success", []) if p["part"] == "lost_dropout"), None)
                if drop is not None and r.ref is not None:
                    lost.setdefault(by_key[r.ref].label, drop["ref"])
                    lost[r.label] = drop["row"]
            if lost:
                notes.append(f"{rows[0].layout.title.split(':')[0]} at {rows[-1].setting}: tasks lost to dropout "
                             f"in {rows[-1].stats['Success']['n']} episodes: "
                             + ", ".join(f"{k} {v:.0f}" for k, v in lost.items()) + ".")
    ablation = tables.get("ablation", [])
    for method in dict.fromkeys(r.method for r in ablation if r.ref is not None):
        mine = [r for r in ablation if r.method == method]
        notes.append(f"Ablation, {mine[0].label} − full system: " + "; ".join(
            f"{r.setting}: {_cmp_text(r, 'Success')}, {_cmp_text(r, 'ReachSteps')}, {_cmp_text(r, 'Utility')}"
            for r in mine) + ".")
    return notes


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
             "- Payment and Gini are not applicable (–) to the centralized baselines (P = 0 by construction) "
             "and are not compared there.",
             f"- Statistics: mean ± sample std (ddof 1) over episodes, all seeds pooled (seeds {list(seeds)}, "
             f"{episodes} episodes each); 95% percentile bootstrap CI of the mean ({N_BOOT} resamples, seeded). "
             "The rows of a table share random numbers on a unit that the table names (in the per-episode "
             "tables every method flies the same (seed, episode) pairs), so each compared row is matched to "
             "its reference by unit: Δ = mean of the paired differences, its paired-bootstrap 95% CI (the units "
             f"resampled), the two-sided paired sign-flip permutation test ({TABLE_N_PERM} sign draws, seeded; "
             "the Wilcoxon signed-rank p is in the CSV), and Holm's step-down correction across the "
             "comparisons of each table (each table says how many). "
             "Own implementations, no scipy.",
             "- What a difference is made of (`uav_crowd_eval/causes.py`, per episode, columns of "
             "`episodes/*.csv`): every task ends delivered or lost to exactly one cause, so a Success "
             "difference is the sum of its causes' differences; Utility = V_task − λ_col·C_col − λ_pay·P; "
             "ReachSteps = route flown + stalled while held + held by no UAV + undelivered counted to T_max. "
             "Its docstring, verbatim:", "", "```", causes.__doc__.strip(), "```", "",
             f"- Known differences between the paper's setting and ours: {PAPER_DIFFERENCES_LINK}.", "",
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
             "tables as CSV: `table*.csv`, `ablation.csv`; figures: `fig*.png`; `summary.json`. "
             f"Known differences of setting from the paper: {PAPER_DIFFERENCES_LINK}.", ""]
    if notes:
        parts += ["## Notes (measured in this run)", ""] + [f"- {n}" for n in notes] + [""]
    for t, rows in tables.items():
        parts += [f"## {rows[0].layout.title}", "", "Ours (mean ± std [95% CI]):", "", markdown(t, rows),
                  f"What each difference is made of (per {rows[0].layout.unit_name} unit; CI and Holm p as "
                  "in the table above):", "", differences(rows),
                  f"Paper: its published values, each marked inside or outside our 95% CI above (known "
                  f"differences of setting: {PAPER_DIFFERENCES_LINK}).", "", paper_beside(t, rows)]
    parts.append(definitions(scenario_cfg, seeds, episodes))
    return "\n".join(parts)

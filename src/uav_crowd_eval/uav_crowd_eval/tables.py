"""Tables 5-8 and the ablation from the per-episode rows: statistics, Markdown and CSV.

Each table is a list of rows; each row holds, per metric, {mean, std, ci_low, ci_high, n}
(stats.summarize over episodes, every seed pooled) and Welch's p against the reference row
(the proposed method of the same setting; the full system for the ablation).
"""
from __future__ import annotations

import csv
import zlib
from dataclasses import dataclass, field

from edge_orchestrator.core.metrics import METRIC_FIELDS, NOT_APPLICABLE

from .experiments import ABLATION_R, P_DROP_LEVELS, R_LEVELS, Cell, nominal_levels
from .methods import ABLATION, MAIN_METHODS, METHODS
from .paper_values import paper_value
from .stats import permutation_test, summarize, welch_t_test

SUMMARY_METRICS = METRIC_FIELDS + ("V_task", "C_col")
SHOWN = {
    "table5": METRIC_FIELDS,
    "table6": ("Success", "Utility", "Payment", "Gini", "ReachSteps"),
    "table7": ("Success", "Utility", "Payment", "Gini", "ReachSteps"),
    "table8": ("Success", "Utility", "Coll(event/step)", "ReachSteps"),
    "ablation": ("Success", "Utility", "Payment", "Gini", "Coll(event/step)", "ReachSteps"),
}
TITLES = {
    "table5": "Table 5: overall comparison (nominal)",
    "table6": "Table 6: unreliable ratio r",
    "table7": "Table 7: participation dropout p_drop",
    "table8": "Table 8: protocol-consistent sweep under r",
    "ablation": f"Ablation (Section 5.8): nominal and r = {ABLATION_R}",
}


@dataclass
class Row:
    key: str
    setting: str
    method: str
    stats: dict
    p_welch: dict = field(default_factory=dict)
    p_perm: dict = field(default_factory=dict)
    ref: str | None = None

    @property
    def label(self) -> str:
        return METHODS[self.method].label


def _values(rows: list, metric: str) -> list:
    return [None if r[metric] == NOT_APPLICABLE else float(r[metric]) for r in rows]


def _layout(scenario) -> dict:
    """table -> [(row key, setting, Cell, reference row key or None)]."""
    r0, p0 = nominal_levels(scenario)
    out = {"table5": [(m, "nominal", Cell(m, r0, p0), None if m == "proposed" else "proposed")
                      for m in MAIN_METHODS]}
    for table, param, levels in (("table6", "r", R_LEVELS), ("table7", "p_drop", P_DROP_LEVELS),
                                 ("table8", "r", R_LEVELS)):
        rows = []
        for lv in levels:
            cell_of = (lambda m: Cell(m, lv, p0)) if param == "r" else (lambda m: Cell(m, r0, lv))
            for m in MAIN_METHODS:
                rows.append((f"{m}@{param}={lv}", f"{param}={lv}", cell_of(m),
                             None if m == "proposed" else f"proposed@{param}={lv}"))
        out[table] = rows
    out["ablation"] = [(m, "nominal", Cell(m, r0, p0), None if m == "full" else "full") for m in ABLATION]
    out["ablation"] += [(f"{m}@r={ABLATION_R}", f"r={ABLATION_R}", Cell(m, ABLATION_R, p0),
                         None if m == "full" else f"full@r={ABLATION_R}") for m in ABLATION]
    return out


def build_tables(cell_rows: dict, scenario) -> dict:
    """{table: [Row]} from {Cell: [per-episode row]}."""
    tables = {}
    for table, layout in _layout(scenario).items():
        rows = {}
        for key, setting, cell, ref in layout:
            eps = cell_rows[cell]
            stats = {m: summarize(_values(eps, m), seed=zlib.crc32(f"{table}|{key}|{m}".encode()))
                     for m in SUMMARY_METRICS}
            rows[key] = (Row(key, setting, cell.method, stats, ref=ref), eps)
        for key, (row, eps) in rows.items():
            if row.ref is None:
                continue
            ref_eps = rows[row.ref][1]
            for m in SUMMARY_METRICS:
                a, b = _values(ref_eps, m), _values(eps, m)
                if any(v is None for v in a + b):
                    row.p_welch[m] = row.p_perm[m] = None
                    continue
                row.p_welch[m] = welch_t_test(a, b)["p"]
                row.p_perm[m] = permutation_test(a, b, seed=zlib.crc32(f"{table}|{key}|{m}|perm".encode()))
        tables[table] = [r for r, _ in rows.values()]
    return tables


def fmt(v, metric: str) -> str:
    if v is None:
        return NOT_APPLICABLE
    return f"{v:.1f}" if metric == "ReachSteps" else f"{v:.3f}"


def fmt_stat(s: dict, metric: str, ci: bool = True) -> str:
    if s["n"] == 0:
        return NOT_APPLICABLE
    out = f"{fmt(s['mean'], metric)} ± {fmt(s['std'], metric)}"
    return out + f" [{fmt(s['ci_low'], metric)}, {fmt(s['ci_high'], metric)}]" if ci else out


def fmt_p(p) -> str:
    return NOT_APPLICABLE if p is None else ("<0.001" if p < 1e-3 else f"{p:.3f}")


def markdown(table: str, rows: list) -> str:
    """Our table (mean ± std [95% CI], n) and Welch p against the reference row."""
    shown = SHOWN[table]
    lines = [f"| Setting | Method | n | " + " | ".join(shown) + " |", "|" + "---|" * (len(shown) + 3)]
    for r in rows:
        lines.append(f"| {r.setting} | {r.label} | {r.stats['Success']['n']} | "
                     + " | ".join(fmt_stat(r.stats[m], m) for m in shown) + " |")
    lines += ["", f"Welch's t-test p (permutation p) against {'the full system' if table == 'ablation' else 'Proposed in the same setting'}:", "",
              f"| Setting | Method | " + " | ".join(shown) + " |", "|" + "---|" * (len(shown) + 2)]
    for r in rows:
        if r.ref is not None:
            lines.append(f"| {r.setting} | {r.label} | " + " | ".join(
                f"{fmt_p(r.p_welch.get(m))} ({fmt_p(r.p_perm.get(m))})" for m in shown) + " |")
    return "\n".join(lines) + "\n"


def paper_markdown(table: str, rows: list) -> str:
    """The paper's published values for the same rows ("–" not applicable or not printed)."""
    shown = SHOWN[table]
    lines = [f"| Setting | Method | " + " | ".join(shown) + " |", "|" + "---|" * (len(shown) + 2)]
    for r in rows:
        cells = []
        for m in shown:
            pv = paper_value(table, r.key, m)
            cells.append(NOT_APPLICABLE if pv is None else
                         fmt(pv[0], m) + ("" if pv[1] is None else f" ± {fmt(pv[1], m)}"))
        lines.append(f"| {r.setting} | {r.label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


CSV_HEADER = ("table", "row", "setting", "method", "metric", "mean", "std", "ci_low", "ci_high", "n",
              "ref", "p_welch", "p_perm", "paper_mean", "paper_std")


def write_csv(path, table: str, rows: list) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(CSV_HEADER)
        for r in rows:
            for m in SUMMARY_METRICS:
                s, pv = r.stats[m], paper_value(table, r.key, m)
                w.writerow([table, r.key, r.setting, r.method, m] + [
                    "" if s[k] is None else s[k] for k in ("mean", "std", "ci_low", "ci_high", "n")]
                    + [r.ref or "", "" if r.p_welch.get(m) is None else r.p_welch[m],
                       "" if r.p_perm.get(m) is None else r.p_perm[m],
                       "" if pv is None else pv[0], "" if pv is None or pv[1] is None else pv[1]])


def summary(tables: dict) -> dict:
    """summary.json: {table: {row: {metric: {mean, std, ci_low, ci_high, n}}}}."""
    return {t: {r.key: {m: dict(r.stats[m]) for m in SUMMARY_METRICS} for r in rows}
            for t, rows in tables.items()}

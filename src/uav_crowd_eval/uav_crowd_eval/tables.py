"""Tables 5-8 and the ablation from the per-episode rows: statistics, Markdown and CSV.

A table is a Layout: its rows (RowSpec: key, setting, the cell whose runs it reads, the key of
the row it is compared with) and the unit its rows share, named by the rows' id fields:
(seed, episode) for the per-episode tables, where every method flies the same episodes
(common random numbers); a campaign table pairs on ("seed",), one value per campaign (the
mean of its episodes). Each row holds, per metric, {mean, std, ci_low, ci_high, n}
(stats.summarize over its runs). Each compared row is matched to its reference by unit
key (never by list order; rows whose units differ are refused) and gets per metric the mean
difference row - reference, its paired-bootstrap 95% CI, the paired sign-flip permutation p
(the table's test), the Wilcoxon signed-rank p beside it, and the Holm-adjusted p over the
table's family: every (compared row, shown metric) with a p-value. A Layout with paired=False
(rows that share no random numbers) is tested unpaired (permutation test, Welch's t beside
it) and labelled so. What the differences in Success, Utility and ReachSteps are made of
comes from causes.PARTS, per unit, where the rows carry those columns.
"""
from __future__ import annotations

import csv
import zlib
from dataclasses import dataclass, field
from typing import NamedTuple, Optional

from edge_orchestrator.core.metrics import METRIC_FIELDS, NOT_APPLICABLE

from .causes import COUNTED, PARTS, part_value
from .experiments import ABLATION_R, P_DROP_LEVELS, R_LEVELS, Cell, nominal_levels
from .methods import ABLATION, CAMPAIGN_METHODS, MAIN_METHODS, METHODS, REFERENCE, RULE_TWINS
from .paper_values import paper_value
from .stats import (bootstrap_diff_ci, holm, paired_bootstrap_ci, paired_permutation_test, permutation_test,
                    summarize, welch_t_test, wilcoxon_signed_rank)

SUMMARY_METRICS = METRIC_FIELDS + ("V_task", "C_col", "FirstAttempt")
SHOWN = {
    "table5": METRIC_FIELDS,
    "table6": ("Success", "FirstAttempt", "Utility", "Payment", "Gini", "ReachSteps"),
    "table7": ("Success", "Utility", "Payment", "Gini", "ReachSteps"),
    "table8": ("Success", "Utility", "Coll(event/step)", "ReachSteps"),
    "ablation": ("Success", "Utility", "Payment", "Gini", "Coll(event/step)", "ReachSteps"),
}
SHOWN.update({f"{t}_campaign": ("FirstAttempt",) + tuple(m for m in SHOWN[t] if m != "FirstAttempt")
              for t in ("table6", "table7", "table8")})
TITLES = {
    "table5": "Table 5: overall comparison (nominal)",
    "table6": "Table 6: unreliable ratio r",
    "table7": "Table 7: participation dropout p_drop",
    "table8": "Table 8: protocol-consistent sweep under r",
    "ablation": f"Ablation (Section 5.8): nominal and r = {ABLATION_R}",
    "table6_campaign": "Table 6 as campaigns: unreliable ratio r, one orchestrator per seed",
    "table7_campaign": "Table 7 as campaigns: participation dropout p_drop, one orchestrator per seed",
    "table8_campaign": "Table 8 as campaigns: protocol-consistent sweep under r, one orchestrator per seed",
}
CAMPAIGN_TABLES = ("table6_campaign", "table7_campaign", "table8_campaign")
EPISODE_UNIT = ("seed", "episode")
CROWD_ONLY = ("Payment", "Gini")   # not applicable to a centralized row (P = 0 by construction)
PAIRED_TEST = "paired sign-flip permutation test"
# sign draws per paired test: p >= 1 / (N + 1), so Holm over a family of m can reach m / (N + 1)
TABLE_N_PERM = 10000
UNPAIRED_TEST = "unpaired permutation test"


class RowSpec(NamedTuple):
    """key: the row's name in the table and its files; setting: as printed; cell: the key of
    its runs in build_tables' cell_rows; ref: the key of the row it is compared with (None: a
    reference row); note: printed after the method's label (e.g. "reference: oracle o_t")."""
    key: str
    setting: str
    cell: object
    ref: Optional[str] = None
    note: str = ""


@dataclass(frozen=True)
class Layout:
    """One table: title, the metrics it shows, its rows, the unit its rows share (id fields of
    the runs; a unit's runs are averaged into one value), and whether they share random
    numbers (paired) at all; reference: how the Markdown names what a row is compared with."""
    title: str
    shown: tuple
    rows: tuple
    unit: tuple = EPISODE_UNIT
    paired: bool = True
    reference: str = "Proposed in the same setting"

    @property
    def test(self) -> str:
        return PAIRED_TEST if self.paired else UNPAIRED_TEST

    @property
    def unit_name(self) -> str:
        return "(" + ", ".join(self.unit) + ")"


@dataclass
class Row:
    key: str
    setting: str
    method: str
    stats: dict
    ref: str | None = None
    note: str = ""
    layout: Layout | None = None
    cell: object = None
    # per metric: {diff, ci_low, ci_high, p, p_wilcoxon, p_welch, p_holm, n}, n = units compared
    cmp: dict = field(default_factory=dict)
    # per decomposed metric: [{part, diff, row, ref}] (row / ref: totals for counted parts, else means)
    parts: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        from .campaign_tables import CampaignCell, LABELS
        m = METHODS.get(self.method) or CAMPAIGN_METHODS.get(self.method)
        name = m.label if m is not None else self.method
        if isinstance(self.cell, CampaignCell):
            name = LABELS[self.method]
        return f"{name} ({self.note})" if self.note else name


def _crowd(method: str) -> bool:
    m = METHODS.get(method) or CAMPAIGN_METHODS.get(method)
    return m is None or m.crowd


def _value(row: dict, metric: str):
    v = row[metric]
    return None if v == NOT_APPLICABLE or v is None else float(v)


def _setting_rows(cell_of, suffix: str, setting: str, note: str = "") -> list:
    """One setting's rows: the main methods against the proposed one, and greedy_direction on
    each dispatch's routes against its learned twin (what learning adds)."""
    rows = [RowSpec(f"{m}{suffix}", setting, cell_of(m), None if m == "proposed" else f"proposed{suffix}", note)
            for m in MAIN_METHODS]
    rows += [RowSpec(f"{rule}{suffix}", setting, cell_of(rule), f"{twin}{suffix}", note)
             for rule, twin in RULE_TWINS.items()]
    return rows


def table_layouts(scenario, campaigns: bool = False) -> dict:
    """table -> Layout (campaigns: also Tables 6-8 as campaigns, from CampaignCell runs). Add a
    row: one more RowSpec (its ref the row it is tested against)."""
    from .campaign_tables import CampaignCell

    r0, p0 = nominal_levels(scenario)
    t5 = _setting_rows(lambda m: Cell(m, r0, p0), "", "nominal")
    t5.append(RowSpec(REFERENCE, "nominal", Cell(REFERENCE, r0, p0), "proposed",
                      "a reference, not a method: it reads the whole-map BFS progress"))
    out = {"table5": Layout(TITLES["table5"], SHOWN["table5"], tuple(t5))}
    sweeps = (("table6", "r", R_LEVELS), ("table7", "p_drop", P_DROP_LEVELS), ("table8", "r", R_LEVELS))
    for kind, cell_type in (("", Cell), ("_campaign", CampaignCell)):
        if kind and not campaigns:
            continue
        for base, param, levels in sweeps:
            table, rows = base + kind, []
            for lv in levels:
                cell_of = ((lambda m, lv=lv: cell_type(m, lv, p0)) if param == "r"
                           else (lambda m, lv=lv: cell_type(m, r0, lv)))
                rows += _setting_rows(cell_of, f"@{param}={lv}", f"{param}={lv}")
            out[table] = Layout(TITLES[table], SHOWN[table], tuple(rows))
    abl = [RowSpec(m, "nominal", Cell(m, r0, p0), None if m == "full" else "full") for m in ABLATION]
    abl += [RowSpec(f"{m}@r={ABLATION_R}", f"r={ABLATION_R}", Cell(m, ABLATION_R, p0),
                    None if m == "full" else f"full@r={ABLATION_R}") for m in ABLATION]
    out["ablation"] = Layout(TITLES["ablation"], SHOWN["ablation"], tuple(abl),
                             reference="the full system in the same setting")
    return out


def by_unit(runs: list, unit: tuple, what: str) -> dict:
    """{unit key: [runs]}; refused, naming `what`, when a run lacks a unit field."""
    out: dict = {}
    for r in runs:
        missing = [f for f in unit if f not in r]
        if missing:
            raise ValueError(f"{what}: a run has no unit field {missing[0]!r} (unit {unit}, fields {sorted(r)})")
        out.setdefault(tuple(r[f] for f in unit), []).append(r)
    return out


def _unit_mean(runs: list, col) -> Optional[float]:
    """The mean over a unit's runs of a column (or of a function of a run); None if none applies."""
    vals = [v for v in (col(r) if callable(col) else _value(r, col) for r in runs) if v is not None]
    return sum(vals) / len(vals) if vals else None


def match_units(table: str, row_key: str, runs: dict, ref_key: str, ref_runs: dict) -> list:
    """The unit keys the row and its reference share, in sorted order; refused unless both hold
    the same units with as many runs each."""
    only_row, only_ref = sorted(set(runs) - set(ref_runs)), sorted(set(ref_runs) - set(runs))
    if only_row or only_ref:
        eg = (only_row or only_ref)[0]
        raise ValueError(f"{table}: row {row_key!r} and its reference {ref_key!r} do not fly the same units: "
                         f"{len(only_row)} only in the row, {len(only_ref)} only in the reference (e.g. {eg})")
    for k in sorted(runs):
        if len(runs[k]) != len(ref_runs[k]):
            raise ValueError(f"{table}: unit {k}: row {row_key!r} has {len(runs[k])} runs, "
                             f"its reference {ref_key!r} {len(ref_runs[k])}")
    return sorted(runs)


def compare(x: list, y: list, paired: bool, seed: int) -> dict:
    """Row values x against reference values y (one per unit, in the same unit order when
    paired): {diff, ci_low, ci_high, p, p_wilcoxon, p_welch, n}."""
    if paired:
        lo, hi = paired_bootstrap_ci(x, y, seed=seed)
        return {"diff": sum(x) / len(x) - sum(y) / len(y), "ci_low": lo, "ci_high": hi,
                "p": paired_permutation_test(x, y, TABLE_N_PERM, seed=seed + 1),
                "p_wilcoxon": wilcoxon_signed_rank(x, y)["p"], "p_welch": None, "n": len(x)}
    lo, hi = bootstrap_diff_ci(x, y, seed=seed)
    return {"diff": sum(x) / len(x) - sum(y) / len(y), "ci_low": lo, "ci_high": hi,
            "p": permutation_test(x, y, TABLE_N_PERM, seed=seed + 1), "p_wilcoxon": None,
            "p_welch": welch_t_test(x, y)["p"], "n": len(x)}


def _parts(units: list, runs: dict, ref_runs: dict) -> dict:
    """{metric: [{part, diff, row, ref}]} for the metrics causes.PARTS decomposes, largest
    |diff| first (diff: the part's share of the metric's difference; row / ref: the column's
    totals over the runs for a count, else its means); {} where the runs carry no such columns.
    Also "recovered" (tasks delivered after a re-dispatch, totals) and "runs" (per side)."""
    out = {}
    if not units:
        return out
    sample = runs[units[0]][0]
    needed = [col for parts in PARTS.values() for col, _, _ in parts] + ["redispatched_delivered"]
    if any(col not in sample for col in needed):
        return out
    n = sum(len(runs[k]) for k in units)
    for metric, parts in PARTS.items():
        rows = []
        for part in parts:
            a = [_unit_mean(runs[k], lambda r, p=part: part_value(r, p)) for k in units]
            b = [_unit_mean(ref_runs[k], lambda r, p=part: part_value(r, p)) for k in units]
            col = part[0]
            tot_a, tot_b = (sum(float(r[col]) for k in units for r in rs[k]) for rs in (runs, ref_runs))
            if col not in COUNTED:
                tot_a, tot_b = tot_a / n, tot_b / n
            rows.append({"part": col, "diff": sum(a) / len(a) - sum(b) / len(b), "row": tot_a, "ref": tot_b})
        out[metric] = sorted(rows, key=lambda p: -abs(p["diff"]))
    out["recovered"] = {side: sum(float(r["redispatched_delivered"]) for k in units for r in rs[k])
                        for side, rs in (("row", runs), ("ref", ref_runs))}
    out["runs"] = n
    return out


def build_tables(cell_rows: dict, scenario, layouts: Optional[dict] = None) -> dict:
    """{table: [Row]} from {cell: [per-run row]} (layouts: {table: Layout}, default table_layouts)."""
    tables = {}
    for table, lay in (layouts or table_layouts(scenario)).items():
        rows, units = {}, {}
        for spec in lay.rows:
            spec = RowSpec(*spec)
            if spec.cell not in cell_rows:
                raise ValueError(f"{table}: row {spec.key!r}: no runs for {spec.cell}")
            runs = cell_rows[spec.cell]
            stats = {m: summarize([_value(r, m) for r in runs], seed=zlib.crc32(f"{table}|{spec.key}|{m}".encode()))
                     for m in SUMMARY_METRICS}
            method = spec.cell.method if hasattr(spec.cell, "method") else runs[0]["method"]
            rows[spec.key] = Row(spec.key, spec.setting, method, stats, spec.ref, spec.note, lay, cell=spec.cell)
            units[spec.key] = by_unit(runs, lay.unit, f"{table} row {spec.key!r}")
        for row in rows.values():
            if row.ref is None:
                continue
            if row.ref not in rows:
                raise ValueError(f"{table}: row {row.key!r}: its reference {row.ref!r} is not a row of the table")
            mine, ref = units[row.key], units[row.ref]
            keys = match_units(table, row.key, mine, row.ref, ref) if lay.paired else None
            for m in SUMMARY_METRICS:
                if m in CROWD_ONLY and not (_crowd(row.method) and _crowd(rows[row.ref].method)):
                    row.cmp[m] = None
                    continue
                if lay.paired:
                    a = [_unit_mean(mine[k], m) for k in keys]
                    b = [_unit_mean(ref[k], m) for k in keys]
                else:
                    a = [_unit_mean(v, m) for _, v in sorted(mine.items())]
                    b = [_unit_mean(v, m) for _, v in sorted(ref.items())]
                if not a or not b or any(v is None for v in a + b):
                    row.cmp[m] = None
                    continue
                row.cmp[m] = compare(a, b, lay.paired, zlib.crc32(f"{table}|{row.key}|{m}|cmp".encode()))
            if lay.paired:
                row.parts = _parts(keys, mine, ref)
        family = [(r, m) for r in rows.values() if r.ref is not None for m in lay.shown if r.cmp.get(m)]
        for (r, m), p in zip(family, holm([r.cmp[m]["p"] for r, m in family])):
            r.cmp[m]["p_holm"] = p
        tables[table] = list(rows.values())
    return tables


def family_size(rows: list) -> int:
    """How many p-values Holm's correction ran over in this table."""
    return sum(1 for r in rows for c in r.cmp.values() if c and "p_holm" in c)


def comparison_label(rows: list) -> str:
    """The table's test, unit and correction, in words."""
    lay = rows[0].layout
    kind = (f"{lay.test} over {lay.unit_name} pairs" if lay.paired
            else f"{lay.test} (the rows share no random numbers)")
    return (f"{kind}, Holm across the {family_size(rows)} comparisons of this table "
            f"(every compared row x the metrics shown)")


def fmt(v, metric: str) -> str:
    if v is None:
        return NOT_APPLICABLE
    return f"{v:.1f}" if metric == "ReachSteps" else f"{v:.3f}"


def fmt_diff(v, metric: str) -> str:
    """A signed difference; no sign where it rounds to zero."""
    if v is None:
        return NOT_APPLICABLE
    text = fmt(abs(v), metric)
    return text if text == fmt(0.0, metric) else ("+" if v > 0 else "−") + text


def fmt_stat(s: dict, metric: str, ci: bool = True) -> str:
    if s["n"] == 0:
        return NOT_APPLICABLE
    out = f"{fmt(s['mean'], metric)} ± {fmt(s['std'], metric)}"
    return out + f" [{fmt(s['ci_low'], metric)}, {fmt(s['ci_high'], metric)}]" if ci else out


def fmt_p(p) -> str:
    return NOT_APPLICABLE if p is None else ("<0.001" if p < 1e-3 else f"{p:.3f}")


def fmt_cmp(c: Optional[dict], metric: str) -> str:
    """"Δ [CI] p (Holm p)" of one comparison."""
    if c is None:
        return NOT_APPLICABLE
    return (f"{fmt_diff(c['diff'], metric)} [{fmt_diff(c['ci_low'], metric)}, {fmt_diff(c['ci_high'], metric)}] "
            f"p {fmt_p(c['p'])} (Holm {fmt_p(c.get('p_holm'))})")


def markdown(table: str, rows: list) -> str:
    """Our table (mean ± std [95% CI], n), then each row's difference from its reference."""
    lay = rows[0].layout
    shown = lay.shown
    lines = ["| Setting | Method | n | " + " | ".join(shown) + " |", "|" + "---|" * (len(shown) + 3)]
    for r in rows:
        lines.append(f"| {r.setting} | {r.label} | {r.stats['Success']['n']} | "
                     + " | ".join(fmt_stat(r.stats[m], m) for m in shown) + " |")
    units = next((c["n"] for r in rows for c in r.cmp.values() if c), 0)
    lines += ["", f"Difference row − the row it is compared with ({lay.reference}; a greedy_direction row: "
              f"its learned twin on the same routes): Δ [95% {'paired-' if lay.paired else ''}bootstrap CI] "
              f"p (Holm-adjusted p), {units} {lay.unit_name} units; {comparison_label(rows)}.", "",
              "| Setting | Method | vs | " + " | ".join(f"Δ {m}" for m in shown) + " |",
              "|" + "---|" * (len(shown) + 3)]
    label = {r.key: r.label for r in rows}
    for r in rows:
        if r.ref is not None:
            lines.append(f"| {r.setting} | {r.label} | {label[r.ref]} | "
                         + " | ".join(fmt_cmp(r.cmp.get(m), m) for m in shown) + " |")
    return "\n".join(lines) + "\n"


CSV_HEADER = ("table", "row", "setting", "method", "metric", "mean", "std", "ci_low", "ci_high", "n",
              "ref", "p_welch", "p_perm", "paper_mean", "paper_std",
              "diff", "diff_ci_low", "diff_ci_high", "p_paired", "p_wilcoxon", "p_holm", "test", "unit")


def _blank(v):
    return "" if v is None else v


def write_csv(path, table: str, rows: list) -> None:
    """One line per (row, metric); p_perm: the unpaired permutation test and p_welch Welch's t,
    filled only in an unpaired table; p_paired (sign-flip) and p_wilcoxon in a paired one;
    p_holm only for the metrics of the table's Holm family (those shown)."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(CSV_HEADER)
        for r in rows:
            lay = r.layout
            for m in SUMMARY_METRICS:
                s, pv, c = r.stats[m], paper_value(table, r.key, m), r.cmp.get(m) or {}
                paired = lay.paired and bool(c)
                w.writerow([table, r.key, r.setting, r.method, m] + [
                    _blank(s[k]) for k in ("mean", "std", "ci_low", "ci_high", "n")]
                    + [r.ref or "", _blank(c.get("p_welch")), "" if paired else _blank(c.get("p")),
                       "" if pv is None else pv[0], "" if pv is None or pv[1] is None else pv[1]]
                    + [_blank(c.get(k)) for k in ("diff", "ci_low", "ci_high")]
                    + [_blank(c.get("p")) if paired else "", _blank(c.get("p_wilcoxon")), _blank(c.get("p_holm")),
                       lay.test if r.ref else "", " ".join(lay.unit) if r.ref else ""])


def designs(tables: dict) -> dict:
    """summary.json's `tests`: per table how its rows were compared."""
    out = {}
    for t, rows in tables.items():
        lay = rows[0].layout
        out[t] = {"kind": "paired" if lay.paired else "unpaired", "unit": lay.unit_name, "test": lay.test,
                  "correction": "holm", "comparisons": family_size(rows)}
    return out


def summary(tables: dict) -> dict:
    """summary.json: {table: {row: {metric: {mean, std, ci_low, ci_high, n}}}, "tests": designs(),
    "differences": {table: {row: {metric: {ref, diff, ci_low, ci_high, p, p_holm, p_wilcoxon}}}}}."""
    out = {t: {r.key: {m: dict(r.stats[m]) for m in SUMMARY_METRICS} for r in rows} for t, rows in tables.items()}
    out["tests"] = designs(tables)
    keys = ("diff", "ci_low", "ci_high", "p", "p_holm", "p_wilcoxon")
    out["differences"] = {t: {r.key: {m: {"ref": r.ref, **{k: c.get(k) for k in keys}} for m, c in r.cmp.items() if c}
                              for r in rows if r.ref is not None} for t, rows in tables.items()}
    return out

"""`paper` / `python -m uav_crowd_eval.cli`: the batch evaluator of Section 5.

Runs every method and stress level (experiments.plan_cells), then writes into --out:
episodes/*.csv (one per scenario setting), table5..table8 and ablation as .md and .csv,
ablation_families.md/.csv (the ablation per map family and observation mode, families.py),
fig8..fig12 PNGs, RESULTS.md and summary.json; the campaign table (campaign_table.py:
campaign.md/.csv, fig13_campaign.png); the operations table (operations.py: operations.md/.csv and
fig14_operations.png, a lambda sweep per dispatch rule). Every seed is an evaluation seed (uav_crowd_common.seeds;
another is refused). Each file written gets its MANIFEST.json entry (uav_crowd_common.manifest: commit, command,
seeds, wall time, sha256) in the results folder --out lies in. --quick is the CI mode (< 1 minute), into
results-quick/ by default. A folder that already holds results is kept unless --force.
"""
from __future__ import annotations

import argparse
import csv
import json
import pathlib
import sys
import time

from edge_orchestrator.core.incentives import IncentiveParams
from sim_world.core.observation import DEFAULT_MODE
from sim_world.core.scenario import sample_episode
from sim_world.core.scenario_io import SUFFIXES, default_scenario, load_scenario, load_scenarios

from uav_crowd_common import manifest
from uav_crowd_common.cli import add_debug, guarded
from uav_crowd_common.seeds import PAPER_SEED, by_role, describe, require_or_exit

from .experiments import CSV_COLUMNS, P_DROP_LEVELS, R_LEVELS, nominal_levels, plan_cells, run_cells, \
    scenario_config, with_stress
from .families import FAMILIES, FAMILY_METHODS, NAVIGATORS, family_markdown, run_family_ablation, write_family_csv
from .report import measured_notes, results_md
from .methods import BASELINES
from .tables import build_tables, markdown, summary, table_layouts, write_csv

QUICK = {"seeds": (PAPER_SEED, PAPER_SEED + 1), "episodes": 4, "family_episodes": 2}
FIG12 = ("centralized_ppo", "proposed")
FULL = {"seeds": tuple(PAPER_SEED + i for i in range(5)), "episodes": 60, "family_episodes": 20}
CAMPAIGN_SEED = PAPER_SEED + 200   # evaluation seeds as well
CAMPAIGNS = {"quick": ((CAMPAIGN_SEED,), 2),
             "full": (tuple(CAMPAIGN_SEED + i for i in range(4)), 20)}   # (seeds, episodes K)
# Tables 6-8 as campaigns (campaign_tables.py): more seeds, since their unit is (seed, episode)
# of the second halves; the first four are the campaign table's
CAMPAIGN_TABLES = {"quick": ((CAMPAIGN_SEED,), 2),
                   "full": (tuple(CAMPAIGN_SEED + i for i in range(8)), 20)}
OPERATIONS_SEED = PAPER_SEED + 300   # evaluation seeds as well
OPERATIONS = {"quick": ((OPERATIONS_SEED,), 200, (0.5,)),
              "full": (tuple(OPERATIONS_SEED + i for i in range(4)), 1000, (0.1, 0.5, 1.0))}


def parse_args(argv=None):
    p = argparse.ArgumentParser(prog="paper", description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="CI mode: 2 seeds x 4 episodes per row")
    p.add_argument("--out", default=None, help="output folder (default: results/; --quick: results-quick/)")
    p.add_argument("--force", action="store_true", help="replace the results already in --out")
    p.add_argument("--scenario", default=None,
                   help="scenario file or folder (first file used; default: the paper's defaults)")
    p.add_argument("--seeds", default=None, help=f"comma-separated {describe('evaluation')} "
                   f"(default: {PAPER_SEED}..{PAPER_SEED + 4}; quick the first two)")
    p.add_argument("--episodes", type=int, default=None, help="episodes per seed per row (default 60; quick 4)")
    p.add_argument("--family-episodes", type=int, default=None,
                   help="episodes per seed per row of the per-family ablation (default 20; quick 2; 0: none)")
    p.add_argument("--campaign", type=int, default=None, metavar="K",
                   help="episodes per campaign of the campaign table (default 20; quick 2)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--jobs", type=int, default=1,
                   help="processes running the tables' cells (results do not depend on it; default 1)")
    add_debug(p)
    a = p.parse_args(argv)
    a.out = a.out or ("results-quick" if a.quick else "results")
    preset = QUICK if a.quick else FULL
    try:
        a.seeds = tuple(int(s) for s in a.seeds.split(",")) if a.seeds else preset["seeds"]
    except ValueError:
        p.error(f"--seeds: comma-separated integers, got {a.seeds!r}")
    a.seeds = tuple(require_or_exit("paper", "evaluation", a.seeds, "--seeds"))
    if a.jobs < 1:
        p.error(f"--jobs: must be >= 1, got {a.jobs}")
    a.episodes = preset["episodes"] if a.episodes is None else a.episodes
    if a.episodes < 1:
        p.error(f"--episodes: must be >= 1, got {a.episodes}")
    if a.campaign is not None and a.campaign < 2:
        p.error(f"--campaign: a campaign needs K >= 2 episodes (a second half to judge), got {a.campaign}")
    a.family_episodes = preset["family_episodes"] if a.family_episodes is None else a.family_episodes
    if a.family_episodes < 0:
        p.error(f"--family-episodes: must be >= 0, got {a.family_episodes}")
    return a


def _csv_name(cell, r0, p0) -> str:
    if (cell.r, cell.p_drop) == (r0, p0):
        return "nominal.csv"
    return f"unreliable_r{cell.r}.csv" if cell.p_drop == p0 else f"dropout_p{cell.p_drop}.csv"


def write_episode_csvs(out: pathlib.Path, cell_rows: dict, scenario) -> list:
    r0, p0 = nominal_levels(scenario)
    files: dict = {}
    for cell, rows in cell_rows.items():
        files.setdefault(_csv_name(cell, r0, p0), []).extend(rows)
    (out / "episodes").mkdir(parents=True, exist_ok=True)
    paths = []
    for name, rows in sorted(files.items()):
        path = out / "episodes" / name
        with open(path, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(CSV_COLUMNS), lineterminator="\n")
            w.writeheader()
            w.writerows(rows)
        paths.append(path)
    return paths


def write_campaign_csv(path: pathlib.Path, cell_rows: dict) -> None:
    """The campaign tables' per-episode rows (second halves), one file."""
    rows = [r for cell_rows_ in cell_rows.values() for r in cell_rows_]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(CSV_COLUMNS) + ["campaign_episode"], lineterminator="\n")
        w.writeheader()
        w.writerows(rows)


def _notes(scenario, seeds, episodes, tables) -> list:
    """What this run shows beyond its tables: the tasks no UAV can carry, the dropout draw of
    the scenario, and report.measured_notes (computed from the tables)."""
    cfg = scenario_config(scenario)
    n_tasks = n_bad = 0
    for seed in seeds:
        for k in range(episodes):
            spec = sample_episode(scenario, seed, k)
            cap = max(u.payload_capacity for u in spec.uavs)
            n_tasks += len(spec.tasks)
            n_bad += sum(t.payload > cap for t in spec.tasks)
    window = min(cfg.dropout_window or cfg.t_max, cfg.t_max)
    payload = (f"{n_bad} of {n_tasks} tasks ({100.0 * n_bad / max(n_tasks, 1):.1f}%) in these episodes "
               "need more payload than any UAV of the pool carries; no method can deliver them."
               if n_bad else
               f"Every task of these {n_tasks} can be carried by some UAV of its pool.")
    return [payload, f"Dropout: a UAV drops with probability p_drop at a tick uniform in [1, {window}) "
            f"(scenario dropout_window {cfg.dropout_window}, t_max {cfg.t_max})."] + measured_notes(tables)


def scenarios_of(arg) -> list:
    """[(name, scenario)]: the paper's defaults, one file, or every file of a folder."""
    if arg is None:
        return [("paper_default", default_scenario())]
    path = pathlib.Path(arg)
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix in SUFFIXES)
        if not files:
            raise ValueError(f"--scenario: {path} holds no scenario files ({', '.join(SUFFIXES)})")
        return [(p.stem, load_scenario(p)) for p in files]
    return [(path.stem, load_scenarios(path)[0])]


def main(argv=None, policies=None) -> int:
    """Run the evaluation; policies: optional {name: Policy} replacing the shipped checkpoints.
    A folder of scenarios writes one result folder per file under --out."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(argv)
    args.command = manifest.command_line("paper", argv)
    return guarded("paper", lambda: _run(args, policies), args.debug)


def _run(args, policies) -> int:
    found = scenarios_of(args.scenario)
    outs = [pathlib.Path(args.out) / name if len(found) > 1 else pathlib.Path(args.out)
            for name, _ in found]
    for out in outs:
        if (out / "RESULTS.md").exists() and not args.force:
            raise FileExistsError(17, "holds results already; kept (--out another folder, or "
                                  "--force replaces them)", str(out))
    root = manifest.root_for(args.out)
    head = manifest.commit(root)   # the code that runs, not what is there after
    for (name, scenario), out in zip(found, outs):
        t0, wall0 = time.time(), time.perf_counter()
        evaluate(scenario, out, args, policies)
        manifest.record(manifest.written_since(out, t0), args.command, seeds_used(args),
                        time.perf_counter() - wall0, root, head)
    return 0


def campaign_p(tables: dict, r: float = 0.4) -> dict:
    """summary.json's `p`: per campaign table (Tables 6 and 8 as campaigns) and metric, the
    Holm-adjusted paired p of proposed against each centralized baseline at r."""
    out = {}
    for table in ("table6_campaign", "table8_campaign"):
        rows = {row.key: row for row in tables.get(table, ())}
        for base in BASELINES:
            row = rows.get(f"{base}@r={r}")
            if row is not None:
                out[f"{table}.proposed_vs_{base}"] = {m: c["p_holm"] for m, c in row.cmp.items()
                                                      if c and "p_holm" in c}
    return out


def seeds_used(args) -> dict:
    """Every seed a run flies, by role: the tables', the campaigns' and the operations'."""
    mode = "quick" if args.quick else "full"
    return by_role(evaluation=(*args.seeds, *CAMPAIGNS[mode][0], *CAMPAIGN_TABLES[mode][0],
                               *OPERATIONS[mode][0]))


def evaluate(scenario, out: pathlib.Path, args, policies=None) -> None:
    """Every artefact of one scenario into `out`."""
    from . import figures   # matplotlib: not for --help (it writes its caches on import)

    t0 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    cells = plan_cells(scenario)
    r0, p0 = nominal_levels(scenario)
    keep = {(m, r0, p0, args.seeds[0], k) for m in FIG12 for k in range(min(args.episodes, 10))}
    n_family = len(FAMILIES) * len(NAVIGATORS) * len(FAMILY_METHODS) * len(args.seeds) * args.family_episodes
    total = len(cells) * len(args.seeds) * args.episodes
    from .campaign_tables import campaign_episode_count, run_campaign_cells
    ct_seeds, ct_k = CAMPAIGN_TABLES["quick" if args.quick else "full"]
    ct_k = args.campaign or ct_k
    n_campaign = campaign_episode_count(scenario, ct_seeds, ct_k)
    from tqdm import tqdm
    with tqdm(total=total + n_family + n_campaign, desc="episodes", unit="ep", disable=args.no_progress,
              file=sys.stderr) as bar:
        cell_rows, kept = run_cells(scenario, cells, args.seeds, args.episodes, policies, progress=bar, keep=keep,
                                    jobs=args.jobs)
        family_rows = (run_family_ablation(args.seeds, args.family_episodes, policies, progress=bar)
                       if args.family_episodes else [])
        campaign_cell_rows = run_campaign_cells(scenario, ct_seeds, ct_k, policies, progress=bar, jobs=args.jobs)
    write_episode_csvs(out, cell_rows, scenario)
    write_campaign_csv(out / "episodes" / "campaigns.csv", campaign_cell_rows)
    tables = build_tables({**cell_rows, **campaign_cell_rows}, scenario, table_layouts(scenario, campaigns=True))
    for name, rows in tables.items():
        (out / f"{name}.md").write_text(markdown(name, rows))
        write_csv(out / f"{name}.csv", name, rows)
    ip = IncentiveParams()
    figures.fig8_utility_decomposition(tables["table5"], ip.lambda_col, ip.lambda_pay,
                                       out / "fig8_utility_decomposition.png")
    figures.fig9_nominal(tables["table5"], out / "fig9_nominal.png")
    figures.fig_sweep(tables["table6"], "r", R_LEVELS, "Figure 10: unreliable ratio", out / "fig10_unreliable.png")
    figures.fig_sweep(tables["table7"], "p_drop", P_DROP_LEVELS, "Figure 11: dropout",
                      out / "fig11_dropout.png")
    # Figure 12: the first kept episode in which the proposed method delivers every task
    ks = sorted({k[4] for k in kept})
    ep = next((k for k in ks if kept[("proposed", r0, p0, args.seeds[0], k)].metrics.success == 1.0), ks[0])
    spec = sample_episode(with_stress(scenario, r0, p0), args.seeds[0], ep)
    traj = [(spec, kept[(m, r0, p0, args.seeds[0], ep)]) for m in FIG12]
    figures.fig12_trajectories(traj, out / "fig12_trajectories.png")
    from .campaign_table import campaign_rows, write_campaign
    c_seeds, c_k = CAMPAIGNS["quick" if args.quick else "full"]
    c_k = args.campaign or c_k
    write_campaign(out, campaign_rows(scenario, c_seeds, c_k, policies), c_seeds, c_k)
    from .operations import OPS_DEFAULTS, operations_rows, write_operations
    o_seeds, o_ticks, o_rates = OPERATIONS["quick" if args.quick else "full"]
    o_base = scenario_config(scenario).replace(**OPS_DEFAULTS)
    write_operations(out, operations_rows(o_base, o_seeds, o_ticks, o_rates, policies=policies),
                     o_seeds, o_ticks, o_base)
    (out / "summary.json").write_text(json.dumps({**summary(tables), "seeds": seeds_used(args),
                                                  "default_obs_mode": DEFAULT_MODE,
                                                  "p": campaign_p(tables)}, indent=1) + "\n")
    wall = time.perf_counter() - t0
    report = results_md(tables, scenario_config(scenario), args.seeds, args.episodes, wall,
                        _notes(scenario, args.seeds, args.episodes, tables))
    if family_rows:
        family_md = family_markdown(family_rows, args.seeds, args.family_episodes)
        (out / "ablation_families.md").write_text(family_md)
        write_family_csv(out / "ablation_families.csv", family_rows)
        report += "\n" + family_md
    (out / "RESULTS.md").write_text(report)
    nominal = {r.key: r.stats for r in tables["table5"]}
    for key, st in nominal.items():
        g = st["Gini"]["mean"]
        print(f"{key:16s} Success {st['Success']['mean']:.3f}  ReachSteps {st['ReachSteps']['mean']:.1f}  "
              f"Utility {st['Utility']['mean']:.3f}  Gini {'–' if g is None else f'{g:.3f}'}")
    print(f"wrote {out}/ ({total + n_family} episodes) in {wall:.1f} s")


if __name__ == "__main__":
    sys.exit(main())

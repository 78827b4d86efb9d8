"""The evaluation grid: which (method, unreliable ratio r, dropout p_drop) cells to run, and
running them in batches. Every method of a cell sees the same episodes (same seed and
episode index -> same map, pool, tasks and stress draws: common random numbers).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

from edge_orchestrator.core.metrics import CSV_FIELDS
from sim_world.core.config import ScenarioConfig
from sim_world.core.scenario import FixedMap

from .causes import CAUSE_FIELDS, episode_causes
from .methods import ABLATION, ALIASES, MAIN_METHODS, METHODS, RULE_METHODS, get_method
from .runner import resolve_policy, run_batch

R_LEVELS = (0.0, 0.2, 0.4)       # Table 6 / 8 / Figure 10
P_DROP_LEVELS = (0.0, 0.1, 0.2)  # Table 7 / Figure 11
ABLATION_R = 0.4                 # the ablation is also run under this unreliable ratio
ID_FIELDS = ("method", "unreliable_ratio", "p_drop", "seed", "episode")


@dataclass(frozen=True)
class Cell:
    method: str
    r: float
    p_drop: float


def scenario_config(scenario) -> ScenarioConfig:
    return scenario.config if isinstance(scenario, FixedMap) else scenario


def with_stress(scenario, r: float, p_drop: float):
    """The scenario with its unreliable ratio and dropout probability set."""
    cfg = scenario_config(scenario).replace(unreliable_ratio=float(r), p_drop=float(p_drop))
    if isinstance(scenario, FixedMap):
        return FixedMap(cfg, scenario.grid, scenario.starts, scenario.tasks, scenario.uavs, scenario.name)
    return cfg


def nominal_levels(scenario) -> tuple:
    cfg = scenario_config(scenario)
    return float(cfg.unreliable_ratio), float(cfg.p_drop)


def plan_cells(scenario) -> list:
    """Nominal: every method (aliases reuse their twin); r and p_drop sweeps: the three main
    methods and greedy_direction flying each dispatch's routes; the ablation variants again at
    r = ABLATION_R. Deduplicated, in a fixed order."""
    r0, p0 = nominal_levels(scenario)
    swept = MAIN_METHODS + RULE_METHODS
    cells = [Cell(m, r0, p0) for m in METHODS if m not in ALIASES]
    cells += [Cell(m, r, p0) for r in R_LEVELS for m in swept]
    cells += [Cell(m, r0, p) for p in P_DROP_LEVELS for m in swept]
    cells += [Cell(m, ABLATION_R, p0) for m in METHODS if m not in ALIASES and m in ABLATION]
    seen, out = set(), []
    for c in cells:
        if c not in seen:
            seen.add(c)
            out.append(c)
    return out


def episode_row(res, cell: Cell, scenario_cfg: ScenarioConfig, method=None) -> dict:
    """One per-episode CSV row: ids, the metrics module's CSV fields, then what Success,
    Utility and ReachSteps are made of (causes.CAUSE_FIELDS); method: the MethodConfig flown
    (default the cell's), whose λ_col, λ_pay split Utility."""
    ip = get_method(method or cell.method).orchestrator_config(scenario_cfg).incentives
    row = {"method": cell.method, "unreliable_ratio": cell.r, "p_drop": cell.p_drop, "seed": res.seed,
           "episode": res.episode_index, **res.metrics.to_csv_row(),
           **episode_causes(res, scenario_cfg.t_max, ip.lambda_col, ip.lambda_pay)}
    row["FirstAttempt"] = row["first_delivered"] / row["n_tasks"]
    if abs(row["delivered"] / row["n_tasks"] - res.metrics.success) > 1e-9:   # the causes must add up
        raise ValueError(f"causes: {row['delivered']} of {row['n_tasks']} tasks delivered, but Success is "
                         f"{res.metrics.success} (seed {res.seed}, episode {res.episode_index}, {cell.method})")
    return row


def _run_cell(scenario, cell: Cell, seeds, episodes: int, policies: dict, keep, chunk: int) -> tuple:
    """One cell's ([row], {key: EpisodeResult}) (run_cells' unit of work, in any process)."""
    method = get_method(cell.method)
    policy = resolve_policy(policies.get(method.policy, method.policy))
    scen = with_stress(scenario, cell.r, cell.p_drop)
    cfg = scenario_config(scen)
    out, kept = [], {}
    for seed in seeds:
        for start in range(0, episodes, chunk):
            for res in run_batch(scen, seed, range(start, min(start + chunk, episodes)), method, policy):
                out.append(episode_row(res, cell, cfg))
                key = (cell.method, cell.r, cell.p_drop, res.seed, res.episode_index)
                if keep and key in keep:
                    kept[key] = res
    return out, kept


def map_cells(work, cells, jobs: int = 1, progress=None, size=lambda cell: 1) -> dict:
    """{cell: work(cell)} for every cell, in `jobs` processes (1: in this one). A cell's
    result depends on its seeds only, so any number of jobs gives the same results (tested);
    progress gets size(cell) as each cell ends."""
    if jobs < 1:
        raise ValueError(f"jobs: must be >= 1, got {jobs}")
    out = {}
    if jobs == 1 or len(cells) < 2:
        for cell in cells:
            out[cell] = work(cell)
            if progress is not None:
                progress.update(size(cell))
        return out
    import concurrent.futures as cf
    import multiprocessing as mp
    with cf.ProcessPoolExecutor(jobs, mp_context=mp.get_context("fork")) as pool:
        futures = {pool.submit(work, cell): cell for cell in cells}
        for f in cf.as_completed(futures):
            out[futures[f]] = f.result()
            if progress is not None:
                progress.update(size(futures[f]))
    return {cell: out[cell] for cell in cells}


def run_cells(scenario, cells, seeds, episodes: int, policies=None, chunk: int = 100,
              progress=None, keep=None, jobs: int = 1) -> tuple:
    """Run `episodes` episodes per seed for every cell (in `jobs` processes).

    policies: optional {policy name: Policy} overriding load_policy (tests, custom checkpoints).
    keep: optional set of (method, r, p_drop, seed, episode) whose EpisodeResult to return.
    Returns ({Cell: [row, ...]}, {key: EpisodeResult}); aliases are filled from their twin."""
    work = functools.partial(_run_cell, scenario, seeds=seeds, episodes=episodes, policies=policies or {},
                             keep=keep, chunk=chunk)
    done = map_cells(work, cells, jobs, progress, lambda cell: len(seeds) * episodes)
    rows = {cell: r for cell, (r, _) in done.items()}
    kept = {k: v for _, (_, kp) in done.items() for k, v in kp.items()}
    for alias, twin in ALIASES.items():
        for cell in list(rows):
            if cell.method == twin:
                rows[Cell(alias, cell.r, cell.p_drop)] = [{**r, "method": alias} for r in rows[cell]]
    return rows, kept


CSV_COLUMNS = ID_FIELDS + CSV_FIELDS + ("FirstAttempt",) + CAUSE_FIELDS

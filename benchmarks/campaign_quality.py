"""Campaign quality (issue 13): what the crowd's learned reliability buys in dispatch.

    python benchmarks/campaign_quality.py [--seeds 1000200 1000201 ...] [--episodes 50] [--n-uavs 10]
        [--n-tasks 5] [--r 0.4] [--failure 0.2 0.6] [--over-declare 0.25]
        [--figure docs/figures/campaign_rep.png] [--out docs/results/campaign_quality.txt]
    python benchmarks/campaign_quality.py --sweep gate       # rep_threshold x gamma x eta
    python benchmarks/campaign_quality.py --sweep pheromone  # trail x rho_t x kappa_f x region_cells
    python benchmarks/campaign_quality.py --sweep oracle     # the oracle's own gate and gamma
    python benchmarks/campaign_quality.py --sweep judge      # rep_threshold x gate_after
    python benchmarks/campaign_quality.py --sweep probation --sweep-seeds $(seq 1000020 1000027)
        # rule x gate_fallback x probation_wait
    python benchmarks/campaign_quality.py --sweep eta --sweep-seeds $(seq 1000020 1000035)  # Eq. (3)'s rate
    python benchmarks/campaign_quality.py --ops-only   # the operations section alone
    python benchmarks/campaign_quality.py --sweep schedule --sweep-seeds $(seq 1000020 1000035)
        # Eq. (3)'s rate eta x eta_n0: early outcomes averaged (incentives.reliability_rate)
    python benchmarks/campaign_quality.py --sweep sampling --sweep-seeds $(seq 1000020 1000027)
        # how often a low-rep UAV is tried (gamma, probation_wait) and a heavier prior (eta_n0 4)
    python benchmarks/campaign_quality.py --sweep trial --sweep-seeds $(seq 1000020 1000035)
        # trial_after x probation_pick: every participant tried; probation seeking information

Every dispatch rule of uav_crowd_eval.methods.CAMPAIGN_METHODS flies the same campaigns
(same pools, maps, tasks and stressor draws per (seed, episode): common random numbers) and
the same re-dispatch rules. Paired tests pair (seed, episode); the per-seed test pairs
campaign means. Seeds by role (uav_crowd_common.seeds; another is refused): the sweeps run on
tuning seeds (default 1000020..1000023), the comparison and the operations section on
evaluation seeds (1000200..1000215, 1000200..1000203). Before the registry the sweeps ran on
seeds 0..3 and the comparison on 200..215 (docs/campaigns.md tells how the gate was chosen).
Metrics over the second half of the campaigns (episodes K/2..K-1):
  first-attempt success: share of tasks delivered by the first UAV sent to them;
  learning_gain_ratio = (proposed - random) / (oracle - random) of it;
  rep_mae_at_20: mean_i |rep_i after 20 episodes - true success probability| (proposed);
  gini: mean per-episode payment Gini (Eq. 6).
Operations (issue 13 item 5, uav_crowd_eval.operations.ops_benchmark): per rule, one Poisson
task stream of --ops-duration ticks per --ops-seeds seed at each --ops-rates lambda (the same
streams under every rule): `operations.per_rule[rule]` has delivered_per_1000_ticks,
latency_p95_ticks and deadline_miss_rate at lambda --ops-rate, `operations.sweep` every rate.
Last line: one JSON object, its "seeds" the seeds flown by role.
"""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys
from dataclasses import replace

import numpy as np
from tqdm import tqdm

from sim_world.core.campaign import PoolOptions
from sim_world.core.config import ScenarioConfig
from uav_crowd_eval.campaign import run_campaigns
from uav_crowd_eval.methods import CAMPAIGN_METHODS, CAMPAIGN_PROPOSED, CAMPAIGN_RULES
from uav_crowd_common.names import agent_index
from uav_crowd_common.seeds import CAMPAIGN_EVAL_SEEDS, CAMPAIGN_TUNE_SEEDS, OPS_EVAL_SEEDS, by_role, require_or_exit
from uav_crowd_eval.stats import paired_permutation_test

from results_out import add_out, run

ROOT = pathlib.Path(__file__).resolve().parents[1]
SWEEP_SEEDS = CAMPAIGN_TUNE_SEEDS[:4]


def args_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", type=int, nargs="+", default=list(CAMPAIGN_EVAL_SEEDS), help="evaluation seeds")
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--n-uavs", type=int, default=10)
    p.add_argument("--n-tasks", type=int, default=5)
    p.add_argument("--r", type=float, default=0.4, help="unreliable ratio")
    p.add_argument("--region-radius", type=float, default=0.0,
                   help="disaster region radius (0: one goal cell, the paper's default)")
    p.add_argument("--failure", type=float, nargs=2, default=(0.2, 0.6),
                   help="range of an unreliable UAV's delivery-failure probability")
    p.add_argument("--over-declare", type=float, default=0.25, help="share of over-declaring owners")
    p.add_argument("--sweep", choices=("gate", "pheromone", "oracle", "judge", "probation", "eta",
                                       "schedule", "sampling", "trial"))
    p.add_argument("--sweep-seeds", type=int, nargs="+", default=list(SWEEP_SEEDS), help="tuning seeds")
    p.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "campaign_rep.png"))
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--ops-seeds", type=int, nargs="+", default=list(OPS_EVAL_SEEDS), help="evaluation seeds")
    p.add_argument("--ops-duration", type=int, default=1000, help="ticks per operations run")
    p.add_argument("--ops-rates", type=float, nargs="+", default=[0.1, 0.5, 1.0])
    p.add_argument("--ops-rate", type=float, default=0.5, help="lambda of operations.per_rule")
    p.add_argument("--ops-only", action="store_true", help="the operations section alone")
    add_out(p)
    return p


def second_half(cs, what: str) -> np.ndarray:
    """Per (seed, episode) values of the second half, campaigns in seed order."""
    half = len(cs[0].episodes) // 2
    if what == "first":
        return np.concatenate([c.first[half:] for c in cs])
    return np.concatenate([[getattr(e.metrics, what) or 0.0 for e in c.episodes[half:]] for c in cs])


def play(scenario, seeds, episodes, method, options, bar):
    return run_campaigns(scenario, seeds, episodes, method, options=options, progress=bar)


def never_sent(cs) -> tuple:
    """Shares of the reliable / unreliable UAVs never sent in the second half."""
    rel, bad = [], []
    for c in cs:
        half = len(c.episodes) // 2
        sent = {e["uav"] for r in c.episodes[half:] for e in r.events if e["kind"] in ("assign", "redispatch")}
        for i, u in enumerate(c.pool.unreliable):
            (bad if u else rel).append(f"uav_{i}" not in sent)
    return float(np.mean(rel)) if rel else 0.0, float(np.mean(bad)) if bad else 0.0


OUTCOMES = ("delivered", "delivery_failed", "crashed", "out_of_energy")


def nominal_vs_observed(runs) -> float:
    """mean over UAVs of |nominal true success probability - observed success share|, the
    outcomes of every rule's campaigns pooled (a check on the truth rep_mae is taken against)."""
    gaps = []
    for i_seed in range(len(next(iter(runs.values())))):
        pool = next(iter(runs.values()))[i_seed].pool
        won, tried = np.zeros(pool.n_uavs), np.zeros(pool.n_uavs)
        for cs in runs.values():
            for r in cs[i_seed].episodes:
                for e in r.events:
                    if e["kind"] in OUTCOMES:
                        i = agent_index(e["uav"])
                        tried[i] += 1
                        won[i] += e["kind"] == "delivered"
        seen = tried > 0
        gaps.extend(np.abs(pool.success_probability[seen] - won[seen] / tried[seen]))
    return float(np.mean(gaps))


def summary(cs) -> dict:
    k20 = min(20, len(cs[0].episodes))
    idle_rel, idle_bad = never_sent(cs)
    return {"first_attempt": float(second_half(cs, "first").mean()),
            "success": float(second_half(cs, "success").mean()),
            "utility": float(second_half(cs, "utility").mean()),
            "gini": float(second_half(cs, "gini").mean()),
            "rep_mae_at_20": float(np.mean([c.rep_error(k20) for c in cs])),
            "rep_mae_end": float(np.mean([c.rep_error(len(c.episodes)) for c in cs])),
            "never_sent_reliable": idle_rel, "never_sent_unreliable": idle_bad}


def sweep(kind, scenario, episodes, options, progress, seeds=SWEEP_SEEDS) -> None:
    base = CAMPAIGN_METHODS[{"gate": "aco_rep", "judge": "aco_rep", "pheromone": CAMPAIGN_PROPOSED,
                             "oracle": "oracle", "probation": CAMPAIGN_PROPOSED,
                             "eta": CAMPAIGN_PROPOSED, "schedule": CAMPAIGN_PROPOSED,
                             "sampling": CAMPAIGN_PROPOSED, "trial": CAMPAIGN_PROPOSED}[kind]]
    if kind == "trial":   # rep is learned from the UAVs sent: try each once; probation to the least known
        grid = [(("trial_after", n), ("probation_pick", pick)) for n in (0, 1, 2)
                for pick in ("best", "fewest")]
    elif kind == "sampling":   # rep is learned only from the UAVs dispatch sends: send the doubtful more
        grid = [(("eta", e), ("eta_n0", n0), ("gamma", g), ("probation_wait", w)) for e, n0, g, w in
                ((0.1, 4.0, 4.0, 20), (0.15, 4.0, 4.0, 20), (0.25, 0.0, 2.0, 20), (0.25, 0.0, 4.0, 10),
                 (0.25, 0.0, 2.0, 10), (0.15, 4.0, 4.0, 10), (0.1, 4.0, 4.0, 10))]
    elif kind == "schedule":   # eta_n = max(eta, 1 / (eta_n0 + n)); eta_n0 0: the paper's constant eta
        grid = [(("eta", 0.25), ("eta_n0", 0.0))] + [(("eta", e), ("eta_n0", n0))
                                                     for e in (0.25, 0.15, 0.1) for n0 in (1.0, 2.0)
                                                     if (e, n0) != (0.25, 2.0)]
    elif kind == "eta":   # Eq. (3)'s rate; gate_after = the fewest successes lifting prior 0.5 over 0.8
        grid = [(("eta", e), ("gate_after", math.ceil(math.log(0.2 / 0.5) / math.log(1 - e))))
                for e in (0.1, 0.15, 0.2, 0.25, 0.3)]
    elif kind == "probation":  # a gated UAV re-admitted to a task no ungated UAV took in time
        grid = [(("rule", rule), ("gate_fallback", w is not None), ("probation_wait", w or 0))
                for rule in (CAMPAIGN_PROPOSED, "oracle") for w in (None, 0, 5, 10, 20, 40)]
    elif kind == "judge":     # when the gate starts to judge a UAV (DispatchParams.gate_after)
        grid = [(("rep_threshold", th), ("gamma", 4.0), ("gate_after", n))
                for th in (0.6, 0.7, 0.8) for n in (0, 2, 3, 5)]
    elif kind == "oracle":   # the reference configured as its best user would
        grid = [(("rep_threshold", th), ("gamma", g)) for th in (0.0, 0.6, 0.9) for g in (4.0, 32.0)]
    elif kind == "gate":
        grid = [(("rep_threshold", th), ("gamma", g), ("eta", eta))
                for th in (0.0, 0.5, 0.6, 0.7) for g in (0.0, 2.0, 4.0, 8.0) for eta in (0.2, 0.3)]
    else:
        gate = tuple(x for x in base.dispatch if x[0] in ("rep_threshold", "gamma"))
        grid = [gate + (("pheromone", ph), ("rho_t", rho), ("kappa_f", kf), ("region_cells", rc))
                for ph in ("region", "uav_region") for rho in (0.1, 0.3) for kf in (0.0, 0.1)
                for rc in (4, 16)]
    rows = []
    with tqdm(total=len(grid) * episodes * len(seeds), desc=f"sweep {kind}", unit="ep",
              disable=not progress, file=sys.stderr) as bar:
        for pairs in grid:
            d = dict(pairs)
            own = CAMPAIGN_METHODS[d.pop("rule")] if "rule" in d else base
            eta, eta_n0 = d.pop("eta", own.eta), d.pop("eta_n0", own.eta_n0)
            if kind in ("probation", "eta", "schedule", "sampling", "trial"):   # the rule's own dispatch, the row's fields set
                keep = tuple(x for x in own.dispatch if x[0] not in d)
                m = replace(own, name="sweep", dispatch=keep + tuple(d.items()), eta=eta, eta_n0=eta_n0)
            else:
                m = replace(base, name="sweep", dispatch=tuple(d.items()), eta=eta)
            s = summary(play(scenario, seeds, episodes, m, options, bar))
            rows.append({**{k: v for k, v in pairs}, **s})
    rows.sort(key=lambda r: (-r["first_attempt"], r["rep_mae_at_20"]))
    keys = [k for k, _ in grid[0]]
    print(" ".join(f"{k:>13}" for k in keys), " first  success  gini  rep_mae@20")
    for r in rows:
        print(" ".join(f"{r[k]!s:>13}" for k in keys),
              f"{r['first_attempt']:.3f}  {r['success']:.3f}  {r['gini']:.3f}  {r['rep_mae_at_20']:.3f}")
    print(json.dumps({"sweep": kind, "seeds": by_role(tuning=seeds), "episodes": episodes, "best": rows[0],
                      "rows": rows}))


def operations(a, scenario) -> dict:
    """The operations section (printed as a table too); the campaign scenario, goals spread."""
    from uav_crowd_eval.operations import OPS_DEFAULTS, OPS_RULES, operations_markdown, ops_benchmark
    sc = scenario.replace(region_radius=max(a.region_radius, OPS_DEFAULTS["region_radius"]))
    with tqdm(total=len(OPS_RULES) * len(set(a.ops_rates) | {a.ops_rate}) * len(a.ops_seeds),
              desc="operations", unit="run", disable=a.no_progress, file=sys.stderr) as bar:
        ops = ops_benchmark(sc, a.ops_seeds, a.ops_duration, a.ops_rates, a.ops_rate, bar)
    print(operations_markdown(ops["sweep"], a.ops_seeds, a.ops_duration, sc))
    return ops


def main(argv=None) -> int:
    a = args_parser().parse_args(argv)
    prog = "campaign_quality"
    if a.sweep:
        require_or_exit(prog, "tuning", a.sweep_seeds, "--sweep-seeds")
    else:
        require_or_exit(prog, "evaluation", a.ops_seeds, "--ops-seeds")
        if not a.ops_only:
            require_or_exit(prog, "evaluation", a.seeds, "--seeds")
    return run(a.out, lambda: _main(a), argv)


def _main(a) -> None:
    scenario = ScenarioConfig(n_uavs=a.n_uavs, n_tasks=a.n_tasks, unreliable_ratio=a.r,
                              region_radius=a.region_radius)
    options = PoolOptions(failure=tuple(a.failure), over_declare=a.over_declare)
    if a.sweep:
        return sweep(a.sweep, scenario, a.episodes, options, not a.no_progress, a.sweep_seeds)
    if a.ops_only:
        return print(json.dumps({"operations": operations(a, scenario), "seeds": by_role(evaluation=a.ops_seeds)}))
    runs = {}
    with tqdm(total=len(CAMPAIGN_RULES) * a.episodes * len(a.seeds), desc="campaigns", unit="ep",
              disable=a.no_progress, file=sys.stderr) as bar:
        for rule in CAMPAIGN_RULES:
            runs[rule] = play(scenario, a.seeds, a.episodes, rule, options, bar)
    stats = {rule: summary(cs) for rule, cs in runs.items()}
    print(f"{len(a.seeds)} campaigns x {a.episodes} episodes, N={a.n_uavs}, tasks={a.n_tasks}, "
          f"r={a.r}, failure~U{tuple(a.failure)}, over-declare {a.over_declare}; 2nd half:")
    print(f"{'rule':<20} first  success  utility  gini   rep_mae@20  rep_mae@end  idle(rel/unrel)")
    for rule, s in stats.items():
        print(f"{rule:<20} {s['first_attempt']:.3f}  {s['success']:.3f}    {s['utility']:.3f}    "
              f"{s['gini']:.3f}  {s['rep_mae_at_20']:.3f}       {s['rep_mae_end']:.3f}        "
              f"{s['never_sent_reliable']:.2f}/{s['never_sent_unreliable']:.2f}")
    fa = {rule: second_half(cs, "first") for rule, cs in runs.items()}
    per_seed = {rule: np.array([c.first[len(c.first) // 2:].mean() for c in cs]) for rule, cs in runs.items()}
    prop, rnd, orc = (stats[r]["first_attempt"] for r in (CAMPAIGN_PROPOSED, "random", "oracle"))
    gain = (prop - rnd) / (orc - rnd) if orc != rnd else float("nan")
    out = {
        "learning_gain_ratio": gain,
        "rep_mae_at_20": stats[CAMPAIGN_PROPOSED]["rep_mae_at_20"],
        "p_proposed_vs_random": paired_permutation_test(fa[CAMPAIGN_PROPOSED], fa["random"]),
        "p_gating_on_vs_off": paired_permutation_test(fa["aco_rep"], fa["aco_norep"]),
        "p_pheromone_on_vs_off": paired_permutation_test(fa[CAMPAIGN_PROPOSED], fa["aco_rep"]),
        "p_trail_alone_vs_no_rep": paired_permutation_test(fa["aco_pheromone"], fa["aco_norep"]),
        "p_per_seed_proposed_vs_random": paired_permutation_test(per_seed[CAMPAIGN_PROPOSED],
                                                                 per_seed["random"]),
        "gini": {r: s["gini"] for r, s in stats.items()},
        "first_attempt": {r: s["first_attempt"] for r, s in stats.items()},
        "success": {r: s["success"] for r, s in stats.items()},
        "truth_nominal_vs_observed": nominal_vs_observed(runs),
        "oracle": stats["oracle"], "auction": stats["auction"], "proposed": CAMPAIGN_PROPOSED,
        "p_proposed_vs_auction": paired_permutation_test(fa[CAMPAIGN_PROPOSED], fa["auction"]),
        "proposed_stats": stats[CAMPAIGN_PROPOSED],
        "config": {"seeds": a.seeds, "episodes": a.episodes, "n_uavs": a.n_uavs, "n_tasks": a.n_tasks,
                   "r": a.r, "failure": list(a.failure), "over_declare": a.over_declare,
                   "region_radius": a.region_radius},
    }
    out["targets_met"] = {"learning_gain_ratio": gain >= 0.8, "rep_mae_at_20": out["rep_mae_at_20"] <= 0.1,
                          "p_proposed_vs_random": out["p_proposed_vs_random"] < 0.01,
                          "p_gating_on_vs_off": out["p_gating_on_vs_off"] < 0.01,
                          "gini.proposed": out["gini"][CAMPAIGN_PROPOSED] <= 0.2}
    out["operations"] = operations(a, scenario)
    if a.figure:
        from uav_crowd_eval.figures import campaign_rep_figure
        path = pathlib.Path(a.figure)
        path.parent.mkdir(parents=True, exist_ok=True)
        campaign_rep_figure(runs[CAMPAIGN_PROPOSED][0], path)
        shown = path.resolve().relative_to(ROOT) if path.resolve().is_relative_to(ROOT) else path.name
        print(f"figure: {shown}")   # no path of this machine in the output
    out["seeds"] = by_role(evaluation=(*a.seeds, *a.ops_seeds))
    print(json.dumps(out))


if __name__ == "__main__":
    sys.exit(main())

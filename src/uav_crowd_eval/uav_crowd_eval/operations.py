"""Operations mode in-process (issue 13 item 5): one long episode per seed with a task stream.

`operations_scenario` turns a scenario into an operations one (ops_config.OperationsConfig: a
Poisson stream of `rate` tasks per tick for `duration` ticks, the depot recharging); the
runner plays it as any episode (run_specs), the orchestrator settling each task by Eqs.
(2)-(4) as its outcome comes; the figures are edge_orchestrator.core.ops_metrics'.
`operations_rows` is the lambda sweep per dispatch rule of `make paper`'s operations table
(operations.md / .csv, fig14_operations.png) and of benchmarks/campaign_quality.py's `operations` section.

    python -m uav_crowd_eval.operations --rate 0.05 --duration 1000 --rule aco_rep_pheromone
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import pathlib
import sys

from edge_orchestrator.core.ops_metrics import mean_ops
from sim_world.core.config import ScenarioConfig
from sim_world.core.scenario import sample_episode
from sim_world.core.scenario_io import default_scenario, load_scenario
from uav_crowd_common.seeds import OPS_EVAL_SEEDS, require

from .methods import CAMPAIGN_METHODS, CAMPAIGN_PROPOSED, campaign_method
from .runner import run_specs

# the oracle needs a campaign's truth (campaign.py), so it is not an operations rule
OPS_RULES = ("random", "nearest", CAMPAIGN_PROPOSED, "auction")
OPS_RATES = (0.1, 0.5, 1.0)
OPS_DEFAULTS = {"region_radius": 8.0, "unreliable_ratio": 0.2}   # goals spread, some UAVs fail
COLUMNS = ("rule", "rate", "delivered_per_1000_ticks", "deadline_miss_rate", "latency_p50_ticks",
           "latency_p95_ticks", "utilisation", "payments_total", "gini", "delivered", "arrived")


def operations_scenario(scenario, rate: float, duration: int, **ops) -> ScenarioConfig:
    """scenario (a ScenarioConfig) in operations mode; ops: further OperationsConfig fields
    (recharge_rate, depot_radius, reserve, recharge_points), over the scenario's own when it
    has them. Bad values raise ConfigError naming the field."""
    if not isinstance(scenario, ScenarioConfig):
        raise ValueError(f"scenario: operations mode needs a ScenarioConfig, got {type(scenario).__name__}")
    own = {} if scenario.operations is None else dataclasses.asdict(scenario.operations)
    return scenario.replace(operations={**own, "rate": rate, "duration": duration, **ops})


def run_operations(scenario: ScenarioConfig, seeds, rule, policy=None) -> list:
    """Episode 0 of each seed of an operations scenario under one rule: [EpisodeResult] (.ops)."""
    if scenario.operations is None:
        raise ValueError("scenario: operations is not set (operations_scenario)")
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds: need at least one seed")
    return run_specs([sample_episode(scenario, s, 0) for s in seeds], campaign_method(rule), policy)


def operations_rows(scenario, seeds, duration: int, rates=OPS_RATES, rules=OPS_RULES,
                    policies=None, progress=None, **ops) -> list:
    """[{rule, rate, <mean_ops figures>}] for every rule and rate: the same seeds (so the same
    streams and maps) under every rule."""
    rows = []
    for rate in rates:
        sc = operations_scenario(scenario, rate, duration, **ops)
        for rule in rules:
            policy = (policies or {}).get(CAMPAIGN_METHODS[rule].policy) if rule in CAMPAIGN_METHODS else None
            res = run_operations(sc, seeds, rule, policy)
            rows.append({"rule": rule, "rate": float(rate), **mean_ops([r.ops for r in res])})
            if progress is not None:
                progress.update(len(seeds))
    return rows


def ops_benchmark(scenario, seeds, duration: int, rates=OPS_RATES, headline: float = 0.5,
                  progress=None) -> dict:
    """benchmarks/campaign_quality.py's `operations` section: the sweep's rows, and per rule
    the headline rate's delivered_per_1000_ticks, latency_p95_ticks, deadline_miss_rate."""
    rates = sorted(set(float(r) for r in rates) | {float(headline)})
    rows = operations_rows(scenario, seeds, duration, rates, progress=progress)
    keys = ("delivered_per_1000_ticks", "latency_p95_ticks", "deadline_miss_rate", "latency_p50_ticks",
            "utilisation", "gini")
    per_rule = {x["rule"]: {k: x[k] for k in keys} for x in rows if x["rate"] == float(headline)}
    return {"rate": float(headline), "duration": int(duration), "seeds": [int(s) for s in seeds],
            "n_uavs": scenario.n_uavs, "unreliable_ratio": scenario.unreliable_ratio,
            "region_radius": scenario.region_radius, "per_rule": per_rule, "sweep": rows}


def _f(v, fmt: str) -> str:
    return "–" if v is None else format(v, fmt)


def operations_markdown(rows: list, seeds, duration: int, scenario=None) -> str:
    who = "" if scenario is None else f", N = {scenario.n_uavs}, r = {scenario.unreliable_ratio:g}"
    head = (f"# Operations: a Poisson task stream for {duration} ticks ({len(seeds)} seeds{who}, the same "
            "streams under every rule)\n\n| rule | lambda | delivered / 1000 ticks | deadline miss | "
            "latency p50 | latency p95 | utilisation | payments | Gini |\n"
            "|---|---|---|---|---|---|---|---|---|\n")
    return head + "".join(
        f"| {x['rule']} | {x['rate']:g} | {x['delivered_per_1000_ticks']:.1f} | "
        f"{_f(x['deadline_miss_rate'], '.3f')} | {_f(x['latency_p50_ticks'], '.1f')} | "
        f"{_f(x['latency_p95_ticks'], '.1f')} | {x['utilisation']:.3f} | {x['payments_total']:.1f} | "
        f"{_f(x['gini'], '.3f')} |\n" for x in rows)


def write_operations(out: pathlib.Path, rows: list, seeds, duration: int, scenario=None) -> None:
    """operations.md, operations.csv and fig14_operations.png into `out`."""
    from .figures import operations_figure
    (out / "operations.md").write_text(operations_markdown(rows, seeds, duration, scenario))
    operations_figure(rows, out / "fig14_operations.png")
    with open(out / "operations.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(COLUMNS), lineterminator="\n", extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m uav_crowd_eval.operations",
                                description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default=None, help="scenario file (default: the paper's, "
                   f"with {OPS_DEFAULTS})")
    p.add_argument("--rate", type=float, action="append",
                   help="lambda, tasks per tick (repeat for a sweep; default 0.5)")
    p.add_argument("--duration", type=int, default=1000, help="ticks (default 1000)")
    p.add_argument("--recharge-rate", type=float, default=None, help="battery share per tick at the depot")
    p.add_argument("--uavs", type=int, default=None, help="UAVs (default: the scenario's)")
    p.add_argument("--rule", action="append", choices=sorted(CAMPAIGN_METHODS), help="dispatch rule (repeat)")
    p.add_argument("--seeds", type=int, nargs="+", default=list(OPS_EVAL_SEEDS[:1]),
                   help=f"evaluation seeds (default {OPS_EVAL_SEEDS[0]})")
    a = p.parse_args(argv)
    try:
        require("evaluation", a.seeds, "--seeds")
        sc = load_scenario(a.scenario) if a.scenario else default_scenario().replace(**OPS_DEFAULTS)
        if a.uavs is not None:
            sc = sc.replace(n_uavs=a.uavs)
        ops = {} if a.recharge_rate is None else {"recharge_rate": a.recharge_rate}
        rows = operations_rows(sc, a.seeds, a.duration, a.rate or [0.5], a.rule or list(OPS_RULES), **ops)
    except ValueError as exc:   # ConfigError names the field
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(operations_markdown(rows, a.seeds, a.duration, sc))
    print(json.dumps({"operations": rows}))
    return 0


if __name__ == "__main__":
    sys.exit(main())

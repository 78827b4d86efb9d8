"""The launcher's operations mode (issue 13 item 5): `--operations --rate L --duration T`.

Every node derives the run from its scenario file, so operations mode travels as one: the
launch writes the scenario (--scenario's, else the paper default with goals spread as the
in-process runner's, uav_crowd_eval.operations.OPS_DEFAULTS) with its `operations` set, and
hands that file to every node; the orchestrator is told to keep the episode open to its end
and to append each run's ops metrics (edge_orchestrator.core.ops_metrics) as a JSON line to
RECORD.operations.jsonl beside the recording (a throwaway folder without one).
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path


def add_operations_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--operations", action="store_true",
                        help="operations mode: a Poisson task stream, UAVs recharge at the depot")
    parser.add_argument("--rate", type=float, default=0.5, help="operations: tasks per tick (lambda)")
    parser.add_argument("--duration", type=int, default=1000, help="operations: ticks of the run")
    parser.add_argument("--recharge-rate", type=float, default=None,
                        help="operations: battery share regained per tick at the depot")
    parser.add_argument("--reserve", type=float, default=None,
                        help="operations: battery share kept for the way to recharge (b_min of Eq. 13)")


def _stem(args) -> Path:
    if args.record:
        return Path(args.record[:-5] if args.record.endswith(".mcap") else args.record)
    return Path(tempfile.mkdtemp(prefix="uav_crowd_ops_")) / "run"


def operations_launch(args) -> dict:
    """In operations mode: write the run's scenario, point args.scenario at it and return the
    orchestrator's parameters ({} otherwise). A bad value: SystemExit naming the field."""
    if not getattr(args, "operations", False):
        return {}
    from sim_world.core.config import ConfigError
    from sim_world.core.scenario import sample_episode
    from sim_world.core.scenario_io import resolve_scenarios, save_scenario
    from uav_crowd_eval.operations import OPS_DEFAULTS, operations_scenario

    try:
        base = resolve_scenarios(args.scenario or None, n_uavs=args.uavs)
        if len(base) != 1:
            raise SystemExit(f"--scenario: operations mode takes one scenario, got {len(base)}")
        base = base[0] if args.scenario else base[0].replace(**OPS_DEFAULTS)
        ops = {k: v for k, v in (("recharge_rate", args.recharge_rate), ("reserve", args.reserve))
               if v is not None}
        sc = operations_scenario(base, args.rate, args.duration, **ops)
        for k in range(max(int(args.episodes), 1)):   # each run's map: its recharge points reachable
            sample_episode(sc, args.seed, k)
    except (ConfigError, ValueError) as err:
        raise SystemExit(f"--operations: {err}") from err
    stem = _stem(args)
    stem.parent.mkdir(parents=True, exist_ok=True)
    args.scenario = str(save_scenario(sc, stem.with_name(stem.name + ".operations.yaml")))
    report = stem.with_name(stem.name + ".operations.jsonl")
    print(f"[launch] operations: lambda {sc.operations.rate:g} per tick for {sc.operations.duration} "
          f"ticks; scenario {args.scenario}; metrics {report}", flush=True)
    return {"operations": True, "operations_report": str(report)}

"""Our trainer's sample efficiency per value of one hyperparameter (where a change to
training_speed.py's OURS_TUNED would come from): transitions and training seconds until the greedy policy first
reaches held-out success 0.9 ... 1.0, on tuning maps (seeds.TRAINER_TUNE_SEED, apart from
training_speed's VALIDATION_SEED and the evaluation seeds, so the race's maps are never tuned on).

    python benchmarks/trainer_sweep.py ppo.epochs 4 8 12 [--max-steps 1500000] [--out FILE]

Task and config as the race's ours (training_speed.shipped_config: the shipped local
checkpoint's config, 1 UAV per map, seed 0, one torch thread). A check every 65536
transitions (its time off the clock); a run stops at success 1.0 or at --max-steps.
Transitions to a level do not depend on the machine's load; seconds do.
Last line JSON: {"runs": {value: {"first": {level: [transitions, seconds] or null}, "curve": ...}},
"seeds": by role}.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

_ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(_ROOT / "benchmarks"))

import training_speed as race  # noqa: E402  (its sys.path set-up too)
import race_rules as rules  # noqa: E402
import torch  # noqa: E402
from tqdm import tqdm  # noqa: E402

from uav_agent.core.evaluation import evaluate_policy, held_out_specs  # noqa: E402
from uav_agent.core.policy import policy_from_network  # noqa: E402
from uav_agent.core.training import train, training_source  # noqa: E402
from uav_crowd_common.seeds import TRAINER_TUNE_SEED as TUNE_SEED, by_role  # noqa: E402

from results_out import add_out, run  # noqa: E402

TRAIN_SEED = 0
CHECK_EVERY = 65536
LEVELS = (0.9, 0.95, 0.97, 0.98, 0.99, 1.0)


def sample_efficiency(algo: str, changes: dict, specs, max_steps: int, bar=None) -> dict:
    cfg = race.shipped_config(algo, changes)
    steps = cfg.pop("total_steps")
    meta = race.policy_meta(algo, cfg)
    curve, due, paused, t0 = [], CHECK_EVERY, 0.0, time.perf_counter()

    def check(row, net):
        nonlocal due, paused
        if row["steps"] < due:
            return
        due += CHECK_EVERY
        t = time.perf_counter()
        success = float(evaluate_policy(policy_from_network(net, meta), specs=specs)["success"][0])
        paused += time.perf_counter() - t
        curve.append((int(row["steps"]), round(t - t0 - paused + (time.perf_counter() - t), 1), success))
        if bar is not None:
            bar.n = min(int(row["steps"]), max_steps)
            bar.set_postfix(success=f"{success:.2f}")

    train(algo, training_source(race.ACTION_SET), steps=steps, seed=TRAIN_SEED, callback=check,
          stop=lambda row, net: row["steps"] >= max_steps or bool(curve and curve[-1][2] >= 1.0), **cfg)
    first = {str(lv): next(([n, s] for n, s, ok in curve if ok >= lv), None) for lv in LEVELS}
    return {"first": first, "curve": curve}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("key", help="ALGO.KEY, e.g. ppo.epochs")
    p.add_argument("values", nargs="+", help="JSON values to try, e.g. 4 8 12")
    p.add_argument("--max-steps", type=int, default=1_500_000)
    p.add_argument("--maps", type=int, default=100, help="tuning maps per check (default 100)")
    p.add_argument("--no-progress", action="store_true")
    add_out(p)
    a = p.parse_args(argv)
    try:
        runs = [rules.parse_changes([f"{a.key}={v}"]) for v in a.values]
        algo = a.key.partition(".")[0]
        for changes in runs:
            race.shipped_config(algo, changes[algo])
    except ValueError as err:
        p.error(str(err))
    return run(a.out, lambda: _main(a, algo, runs), argv)


def _main(a, algo, runs) -> int:
    torch.set_num_threads(1)
    specs = held_out_specs(training_source(race.ACTION_SET), a.maps, TUNE_SEED)
    out = {}
    for value, changes in zip(a.values, runs):
        with tqdm(total=a.max_steps, desc=f"{a.key}={value}", unit="step", disable=a.no_progress, leave=False) as bar:
            r = sample_efficiency(algo, changes[algo], specs, a.max_steps, bar)
        out[value] = r
        print(f"{a.key}={value}: first reached (transitions, s): {json.dumps(r['first'])}", flush=True)
    print(json.dumps({"key": a.key, "tune_seed": TUNE_SEED, "maps": a.maps, "runs": out,
                      "seeds": by_role(training=[TRAIN_SEED], tuning=[TUNE_SEED])}))
    return 0


if __name__ == "__main__":
    sys.exit(main())

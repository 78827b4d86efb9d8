"""MAPPO's centralized critic beside PPO's own (issue 12, item 3: "a centralized critic over
the team, MAPPO-style, where it helps"): the same cooperative training twice, the critic
reading each UAV's own o_t (`--critic local`, how the shipped ppo8_local was trained) or every
UAV of its map (`--critic team`, ppo.team_view); the actors are alike and fly alone.

    python benchmarks/team_critic.py [--steps 3000000] [--maps 200]

Training: ppo8_local's setting (`make checkpoints-local`: local mode R = 3, 5 UAVs sharing each
16x16 map at density 0.15, 128x128, seed 0), `--steps` transitions each. Scored greedily on the
same held-out maps (EVAL_SEED) with 5 UAVs per map (success per UAV, UAV-UAV conflicts per
UAV-step) and with 1 (success); paired sign-flip permutation tests per map (both fly the same
maps, starts and goals). Last line JSON: per critic the figures, their paired p-values, and the
training seconds.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

_ROOT = pathlib.Path(__file__).resolve().parents[1]
for pkg in ("sim_world", "planner_node", "uav_agent", "uav_crowd_common", "uav_crowd_eval"):
    sys.path.insert(0, str(_ROOT / "src" / pkg))

import numpy as np  # noqa: E402
import torch  # noqa: E402
from tqdm import tqdm  # noqa: E402

from sim_world.core.config import ScenarioConfig  # noqa: E402
from uav_agent.core.evaluation import EVAL_SEED, evaluate_policy, per_map  # noqa: E402
from uav_crowd_common.seeds import by_role  # noqa: E402
from uav_agent.core.policy import policy_from_network  # noqa: E402
from uav_agent.core.training import train, training_source  # noqa: E402
from uav_crowd_eval.stats import paired_permutation_test  # noqa: E402

from results_out import add_out, run  # noqa: E402

CRITICS = ("local", "team")
N_TEAM = 5
TRAIN_SEED = 0


def score(net, meta, maps: int) -> dict:
    pol = policy_from_network(net, meta)
    team = evaluate_policy(pol, ScenarioConfig(n_uavs=N_TEAM), n_maps=maps, seed=EVAL_SEED)["per_episode"]
    alone = evaluate_policy(pol, ScenarioConfig(n_uavs=1), n_maps=maps, seed=EVAL_SEED)["per_episode"]
    conflicts = per_map(team["conflicts"], N_TEAM, np.nansum) / np.maximum(per_map(team["steps"], N_TEAM, np.nansum), 1.0)
    return {"success_n5": per_map(team["success"], N_TEAM), "conflicts_per_step_n5": conflicts,
            "success_n1": alone["success"]}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=3_000_000, help="training transitions per critic")
    p.add_argument("--maps", type=int, default=200, help="held-out maps scored (default 200)")
    p.add_argument("--no-progress", action="store_true")
    add_out(p)
    a = p.parse_args(argv)
    if a.steps < 1 or a.maps < 1:
        p.error("--steps and --maps must be >= 1")
    return run(a.out, lambda: _main(a), argv)


def _main(a) -> int:
    torch.set_num_threads(1)
    scores, wall = {}, {}
    for critic in CRITICS:
        with tqdm(total=a.steps, desc=f"critic {critic}", unit="step", disable=a.no_progress, leave=False) as bar:
            t0 = time.perf_counter()
            net, _, meta = train("ppo", training_source(8, n_uavs=N_TEAM), steps=a.steps, seed=TRAIN_SEED,
                                 callback=lambda row, _: bar.update(row["steps"] - bar.n),
                                 n_envs=128, hidden=(128, 128), obs_mode="local", critic=critic)
            wall[critic] = round(time.perf_counter() - t0, 1)
        scores[critic] = score(net, meta, a.maps)
        print(f"critic {critic}: trained in {wall[critic]} s; " + ", ".join(
            f"{k} {v.mean():.4f}" for k, v in scores[critic].items()), flush=True)
    out = {"steps": a.steps, "maps": a.maps, "eval_seed": EVAL_SEED, "n_uavs": N_TEAM, "train_s": wall}
    for k in scores["local"]:
        out[k] = {c: round(float(scores[c][k].mean()), 4) for c in CRITICS}
        out[f"p_{k}"] = round(paired_permutation_test(scores["team"][k], scores["local"][k]), 4)
    print("| figure | local critic | team critic | paired p |")
    print("|---|---|---|---|")
    for k in scores["local"]:
        print(f"| {k} | {out[k]['local']:.4f} | {out[k]['team']:.4f} | {out[f'p_{k}']:.4f} |")
    out["seeds"] = by_role(training=[TRAIN_SEED], evaluation=[EVAL_SEED])
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())

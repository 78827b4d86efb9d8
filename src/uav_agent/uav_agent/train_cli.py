"""`train`: PPO or DQN on the batch world; checkpoint (state_dict + JSON), CSV log, PNG curve.

  train --algo dqn --action-set 8 --steps 200000 --seed 0 --out runs/ --name dqn8_local
  train --algo ppo --action-set 8 --cooperative --out runs/          # 3 UAVs share the policy
  train --figures --out figures/      # Figures 6 and 7: trains the five runs, draws both PNGs
  train --algo ppo --n-uavs 5 --name ppo8_local     # the paper's o_t (local, the default), cooperative
  train --algo ppo --obs-mode bfs_oracle --name ppo8_oracle   # the whole-map BFS oracle
  train --algo ppo --obs-mode local --n-uavs 5 --families uniform maze --guide-lookahead 2
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys

from tqdm import tqdm

from uav_crowd_common.cli import add_debug, guarded
from uav_crowd_common.seeds import MAX_TRAIN_SEED, VALIDATION_SEED, require_or_exit

from .core.evaluation import evaluate_policy
from .core.policy import policy_from_network, save_checkpoint
from .core.training import read_csv, train, training_source, write_csv
from sim_world.core.observation import DEFAULT_MODE, MODES

COOPERATIVE_UAVS = 3
FIG6 = [("dqn", 4, 1), ("ppo", 4, 1)]
FIG7 = [("dqn", 8, 1), ("ppo", 8, 1), ("ppo", 8, COOPERATIVE_UAVS)]


def run_name(algo: str, action_set: int, n_uavs: int) -> str:
    return f"{algo}{action_set}" + (f"_coop{n_uavs}" if n_uavs > 1 else "")


def train_one(algo, action_set, out, name=None, grid=16, density=0.15, n_uavs=1, scenario=None,
              steps=None, seed=0, eval_maps=200, quiet=False, **overrides) -> dict:
    source = training_source(action_set, grid, density, n_uavs, scenario)
    name = name or run_name(algo, action_set, n_uavs)
    bar = tqdm(total=steps, desc=name, unit="step", disable=quiet, file=sys.stderr, dynamic_ncols=True)

    def progress(row, _net):
        bar.total = bar.total or row["steps"]
        bar.update(row["steps"] - bar.n)
        bar.set_postfix(ret=f"{row['mean_return']:.2f}", succ=f"{row['success']:.3f}")

    net, hist, meta = train(algo, source, steps, seed, callback=progress, **overrides)
    bar.close()
    out = pathlib.Path(out)
    write_csv(hist, out / f"{name}_log.csv")
    if eval_maps:
        pol = policy_from_network(net, meta)
        # tuning maps, 1 UAV, depot start: a score read after a run steers the next run's config
        res = evaluate_policy(pol, n_maps=eval_maps, seed=VALIDATION_SEED)
        meta["held_out"] = {"seed": VALIDATION_SEED, **{k: v for k, v in res.items() if k != "per_episode"}}
    save_checkpoint(net, meta, out, name)
    meta["name"] = name
    plot_curves({name: hist}, out / f"{name}_curve.png", f"{name} learning curve")
    return meta


def plot_curves(runs: dict, path, title: str, smooth: int = 5) -> None:
    """Mean episode return (the paper's unshaped r_t) and success vs environment steps."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for label, hist in runs.items():
        x = np.array([r["steps"] for r in hist])
        for ax, key in zip(axes, ("mean_return", "success")):
            y = np.array([r[key] for r in hist], dtype=float)
            k = min(smooth, len(y))
            ys = np.convolve(np.nan_to_num(y), np.ones(k) / k, mode="valid") if k > 1 else y
            ax.plot(x[len(x) - len(ys):], ys, label=label)
    axes[0].set_ylabel("mean episode reward")
    axes[1].set_ylabel("success rate")
    for ax in axes:
        ax.set_xlabel("environment steps (UAV transitions)")
        ax.ticklabel_format(axis="x", style="sci", scilimits=(3, 3))
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figures(out, steps=None, seed=0, reuse=False, quiet=False) -> list:
    """Figure 6 (DQN vs PPO, A4) and Figure 7 (DQN, PPO, cooperative PPO, A8) from fresh runs."""
    out = pathlib.Path(out)
    made = []
    for fig, runs, title in (("fig6_rewards_a4.png", FIG6, "Figure 6: DQN vs PPO, 4-directional"),
                             ("fig7_rewards_a8.png", FIG7, "Figure 7: DQN, PPO, cooperative, 8-directional")):
        hists = {}
        for algo, a, n in runs:
            name = run_name(algo, a, n)
            csv_path = out / f"{name}_log.csv"
            if not (reuse and csv_path.exists()):
                train_one(algo, a, out, name, n_uavs=n, steps=steps, seed=seed, eval_maps=0, quiet=quiet)
            label = f"{algo.upper()}" + (f" cooperative ({n} UAVs)" if n > 1 else "")
            hists[label] = read_csv(csv_path)
        plot_curves(hists, out / fig, title)
        made.append(out / fig)
    return made


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="train", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--algo", choices=("ppo", "dqn"), default="dqn")
    p.add_argument("--action-set", type=int, choices=(4, 8), default=8)
    p.add_argument("--grid", type=int, default=16)
    p.add_argument("--density", type=float, default=0.15)
    p.add_argument("--scenario", help="scenario file (config or fixed map) to train on")
    p.add_argument("--steps", type=int, default=None, help="env transitions (default: ppo 400k, dqn 200k)")
    p.add_argument("--seed", type=int, default=0, help=f"training seed, 0..{MAX_TRAIN_SEED}")
    p.add_argument("--out", default="runs")
    p.add_argument("--name", default=None, help="checkpoint base name (default ALGO+ACTIONSET)")
    p.add_argument("--n-uavs", type=int, default=1, help="UAVs per env sharing the policy")
    p.add_argument("--cooperative", action="store_true", help=f"same as --n-uavs {COOPERATIVE_UAVS}")
    p.add_argument("--eval-maps", type=int, default=200, help="tuning maps (seed VALIDATION_SEED) scored after training")
    p.add_argument("--figures", action="store_true", help="train the Figure 6/7 runs and draw them")
    p.add_argument("--reuse", action="store_true", help="--figures: reuse existing CSV logs")
    p.add_argument("--pool-size", type=int, default=1024, help="training maps drawn up front")
    p.add_argument("--n-envs", type=int, default=None, help="parallel envs (ppo 128, dqn 64)")
    p.add_argument("--obs-mode", choices=MODES, default=DEFAULT_MODE,
                   help="what the policy reads (sim_world.core.observation)")
    p.add_argument("--obs-radius", type=int, default=None, help="local window radius R (default 3)")
    p.add_argument("--families", nargs="+", default=None,
                   help="train on a mix of map families (data/scenarios/families/; overrides --scenario)")
    p.add_argument("--guide-lookahead", type=int, default=0,
                   help="local mode: in --guide-share of the episodes steer to the shortest route's "
                        "waypoint this many cells ahead (0: always the task goal)")
    p.add_argument("--guide-share", type=float, default=0.5)
    p.add_argument("--hidden", type=int, nargs="+", default=None, help="hidden layer sizes (default 64 64)")
    p.add_argument("--critic", choices=("local", "team"), default=None,
                   help="ppo: the critic reads the UAV's own o_t (local, the default) or every UAV "
                        "of its map (team: MAPPO's centralized critic)")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--force", action="store_true", help="replace a checkpoint of the same name in --out")
    add_debug(p)
    a = p.parse_args(argv)
    require_or_exit("train", "training", [a.seed], "--seed")
    if a.critic and a.algo != "ppo":
        p.error(f"--critic: a PPO setting (DQN has no critic), got --algo {a.algo}")
    return guarded("train", lambda: _run(a), a.debug)


def _run(a) -> int:
    if a.figures:
        for path in figures(a.out, a.steps, a.seed, a.reuse, a.quiet):
            print(path)
        return 0
    scenario = None
    if a.families:
        from sim_world.core.scenario_io import family_scenario
        scenario = tuple(family_scenario(f) for f in a.families)
    elif a.scenario:
        from sim_world.core.scenario_io import load_scenario
        scenario = load_scenario(a.scenario)
    n = COOPERATIVE_UAVS if a.cooperative else a.n_uavs
    existing = pathlib.Path(a.out) / f"{a.name or run_name(a.algo, a.action_set, n)}.pt"
    if existing.exists() and not a.force:
        raise FileExistsError(17, "exists; kept (--name another, or --force replaces it)", str(existing))
    meta = train_one(a.algo, a.action_set, a.out, a.name, a.grid, a.density, n, scenario,
                     a.steps, a.seed, a.eval_maps, a.quiet, pool_size=a.pool_size,
                     obs_mode=a.obs_mode, obs_radius=a.obs_radius,
                     **({"guide_lookahead": a.guide_lookahead, "guide_share": a.guide_share} if a.guide_lookahead else {}),
                     **({"n_envs": a.n_envs} if a.n_envs else {}), **({"hidden": tuple(a.hidden)} if a.hidden else {}),
                     **({"critic": a.critic} if a.critic else {}))
    print(json.dumps({"name": meta["name"], "steps": meta["steps"],
                      "wall_s": round(meta["wall_s"], 1), "held_out": meta.get("held_out")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())

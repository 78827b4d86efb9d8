"""Training speed (issue 12, item 8): our PPO and DQN vs Stable-Baselines3, a fair race in the
`local` observation mode (the paper's o_t: position, goal, an egocentric 7x7 window).

Task (both sides): one UAV per map, 16x16, density 0.15, A8, T_max 200, random starts, the
training reward of uav_agent.core.envs.TRAIN_WEIGHTS with the same potential-based shaping
(reward.step_reward; Gymnasium's UavCrowd-NavLocal-v0 pays it when the weights ask), the
local mode with R = 3 (obs_dim 156), training seeds <= MAX_TRAIN_SEED. Single-UAV: SB3 takes
a single-agent env, so the race drops the shipped checkpoints' 5 UAVs per map.
  ours  the project's trainer (uav_agent.core.training.train) with the config recorded in the
        shipped ppo8_local / dqn8_local JSON (PPO 128 envs, 128x128 tanh, lr 3e-3 annealed,
        3M steps; DQN 16 envs, 128x128 relu, lr 7e-3, eps 0.5 -> 0.02 over 30 % of 1.5M);
        DQN reports every 256 transitions (log_every: callbacks only) so its checks fall on
        the schedule as SB3's per-step callback does.
  sb3   stable_baselines3 PPO / DQN with rl-baselines3-zoo's tuned hyperparameters
        (race_rules.ZOO_PPO: ppo.yml's MiniGrid entries, VecNormalize as their normalize:
        true; race_rules.ZOO_DQN: dqn.yml's LunarLander-v3 / Acrobot-v1), adapted only where
        the race needs it (race_rules.sb3_hyperparameters): as many envs as ours, our
        network sizes, DQN's gradient steps per call as at the zoo's one env (4; the
        literal -1 is one update per transition of 16 envs: ~0.3k transitions/s, success
        0.87-0.93 in 300 s, `--sb3 dqn.gradient_steps=-1`), total_timesteps = SB3's measured
        rate x the budget (a short calibration run first, off the clock) so DQN's epsilon
        really decays in the race.
        Its envs are gym.make("UavCrowd-NavLocal-v0") in a DummyVecEnv: on 2 shared cores
        a SubprocVecEnv pays a pickle round trip per env step for an env step of ~0.1 ms
        (step + observation at B = 1: ~11k/s) and has no spare core to gain on; not
        measured here (--vec-env subproc runs it; 128 PPO envs would be 128 processes).
Both: one torch thread, seed 0, the same wall budget; the clock starts before the envs are
built (set-up included); held-out checks (race_rules.CheckSchedule: after 0.5 s, then every
max(0.5 s, 10 % of the time so far)) fly the greedy policy on the same 100 validation maps
(VAL_SEED, above MAX_TRAIN_SEED), their time off the clock; a run stops at the budget or at
a check with success 1.0 (race_rules.should_stop).
speedup_vs_sb3 = SB3's time to its best held-out success / ours to that same success
(race_rules.speedup; null when ours never reaches it). Target >= 5.
Last line JSON: speedup_vs_sb3 {ppo, dqn}, level, sb3_s_to_best, ours_s_to_level, speedup_at
(the same ratio at successes 0.5 ... 0.98: race_rules.speedups_at), best and
time to best per side, steps, budget_s, sb3 configs, versions.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import platform
import sys
import time

_ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(_ROOT / "benchmarks"))
for pkg in ("sim_world", "planner_node", "uav_agent", "uav_crowd_common"):
    sys.path.insert(0, str(_ROOT / "src" / pkg))

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
from tqdm import tqdm  # noqa: E402

import race_rules as rules  # noqa: E402
from sim_world.core.observation import ObservationSpec  # noqa: E402
from uav_agent.core.envs import TRAIN_WEIGHTS  # noqa: E402
from uav_agent.core.evaluation import VAL_SEED, evaluate_policy, held_out_specs  # noqa: E402
from uav_agent.core.policy import CHECKPOINT_DIR, policy_from_network  # noqa: E402
from uav_agent.core.training import train, training_source  # noqa: E402
from uav_crowd_common.seeds import by_role  # noqa: E402

from results_out import add_out, run  # noqa: E402

ACTION_SET = 8
VAL_MAPS = 100
FIRST_CHECK = 0.5          # s of training before the first held-out check (both sides)
SHIPPED = {"ppo": "ppo8_local", "dqn": "dqn8_local"}  # whose JSON config ours trains with
# ours' changes to that config by default: none. `benchmarks/trainer_sweep.py ppo.epochs 4 8 12`
# on its own tuning maps had 8 epochs reach 0.99 after 262k transitions (4: 983k), but one race
# with `--ours ppo.epochs=8` gave 1.35 against 1.77 / 2.52 shipped: not a change to make on one
# run each (docs/policies.md)
OURS_TUNED = {"ppo": {}, "dqn": {}}
LEVELS = (0.5, 0.8, 0.9, 0.95, 0.98)   # speedup_at: the race read at these successes too


class Clock:
    """Training wall time with the held-out checks taken out, on the race's check schedule."""

    def __init__(self, budget_s: float, bar=None):
        self.budget, self.bar = budget_s, bar
        self.schedule, self.curve, self.paused = rules.CheckSchedule(FIRST_CHECK), [], 0.0
        self.t0 = time.perf_counter()

    def train_s(self) -> float:
        return time.perf_counter() - self.t0 - self.paused

    def check(self, policy, specs, force: bool = False) -> None:
        s = self.train_s()
        if not (self.schedule.due(s) or (force and (not self.curve or s - self.curve[-1][0] > 0.05))):
            return
        t = time.perf_counter()
        success = float(evaluate_policy(policy, specs=specs)["success"][0])
        self.paused += time.perf_counter() - t
        self.schedule.checked(s)
        self.curve.append((round(s, 2), success))
        if self.bar is not None:
            self.bar.n = min(round(s, 1), self.budget)
            self.bar.set_postfix(success=f"{success:.2f}")

    def stop(self) -> bool:
        return rules.should_stop(self.train_s(), self.budget, self.curve[-1][1] if self.curve else None)


def shipped_config(algo: str, changes: dict | None = None) -> dict:
    """Ours' hyperparameters as the shipped local checkpoint recorded them (1 UAV per map here),
    with `changes` (OURS_TUNED, or --ours) applied; an unknown key is a ValueError."""
    hp = json.loads((CHECKPOINT_DIR / f"{SHIPPED[algo]}.json").read_text())["hyperparameters"]
    cfg = {k: (tuple(v) if k == "hidden" else v) for k, v in hp.items() if k not in ("seed", "extra")}
    for key, value in (changes or {}).items():
        if key not in cfg:
            raise ValueError(f"{algo}.{key}: not a hyperparameter of ours (one of {', '.join(sorted(cfg))})")
        cfg[key] = tuple(value) if key == "hidden" else value
    if algo == "dqn":
        cfg["log_every"] = 256   # when the callback runs, not what is learned
    return cfg


def policy_meta(algo: str, cfg: dict) -> dict:
    """What policy_from_network needs to fly ours' network of config cfg at a check."""
    return {"algo": algo, "action_set": ACTION_SET, **ObservationSpec(cfg["obs_mode"], cfg["obs_radius"]).to_meta(),
            "hidden": list(cfg["hidden"]), "activation": cfg["activation"]}


def run_ours(algo: str, specs, budget: float, bar, changes: dict) -> dict:
    cfg = shipped_config(algo, changes)
    meta = policy_meta(algo, cfg)
    steps = cfg.pop("total_steps")
    clock = Clock(budget, bar)
    net, hist, _ = train(algo, training_source(ACTION_SET), steps=steps, seed=0,
                         callback=lambda row, net: clock.check(policy_from_network(net, meta), specs),
                         stop=lambda row, net: clock.stop(), **cfg)
    clock.check(policy_from_network(net, meta), specs, force=True)
    return {"curve": clock.curve, "train_s": clock.train_s(), "steps": int(hist[-1]["steps"]),
            "config": {**cfg, "hidden": list(cfg["hidden"]), "total_steps": steps}, "changed": changes}


class SB3Policy:
    """The greedy SB3 policy as evaluate_policy flies it (VecNormalize's obs statistics as
    they stand at the check)."""

    def __init__(self, model, norm, spec: ObservationSpec):
        self.model, self.norm, self.obs_spec = model, norm, spec
        self.action_set, self.obs_dim, self.name = ACTION_SET, spec.obs_dim, "sb3"

    def act(self, obs):
        o = np.asarray(obs, dtype=np.float32)
        if self.norm is not None:
            o = self.norm.normalize_obs(o).astype(np.float32)
        return np.asarray(self.model.predict(o, deterministic=True)[0], dtype=np.int64)


def _sb3_model(algo: str, cfg: dict, vec_env: str):
    """SB3's envs and model for cfg (race_rules.sb3_hyperparameters)."""
    import sim_world  # noqa: F401  (registers UavCrowd-NavLocal-v0, as `import minigrid` does)
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    env = make_vec_env("UavCrowd-NavLocal-v0", n_envs=cfg["n_envs"], seed=0,
                       vec_env_cls=DummyVecEnv if vec_env == "dummy" else SubprocVecEnv,
                       env_kwargs={"config": training_source(ACTION_SET), "reward_weights": TRAIN_WEIGHTS})
    norm = None
    if cfg["normalize"]:
        env = norm = VecNormalize(env, gamma=cfg["hyperparameters"]["gamma"])
    act_fn = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[cfg["policy"]["activation"]]
    cls = PPO if algo == "ppo" else DQN
    model = cls("MlpPolicy", env, seed=0, verbose=0, device="cpu", **cfg["hyperparameters"],
                policy_kwargs={"net_arch": cfg["policy"]["net_arch"], "activation_fn": act_fn})
    return model, norm


def calibrate_sb3(algo: str, n_envs: int, hidden, vec_env: str, seconds: float, changes: dict) -> tuple:
    """(steps, seconds) of a short SB3 run past its first update: its rate, for total_timesteps."""
    from stable_baselines3.common.callbacks import BaseCallback

    model, _ = _sb3_model(algo, rules.sb3_hyperparameters(algo, n_envs, hidden, 10**9, changes), vec_env)
    t0 = time.perf_counter()

    class Enough(BaseCallback):
        def _on_step(self) -> bool:
            return time.perf_counter() - t0 < seconds or self.model._n_updates == 0

    model.learn(total_timesteps=10**9, callback=Enough())
    return model.num_timesteps, time.perf_counter() - t0


def run_sb3(algo: str, cfg: dict, specs, budget: float, vec_env: str, bar) -> dict:
    from stable_baselines3.common.callbacks import BaseCallback

    spec = ObservationSpec("local")
    clock = Clock(budget, bar)
    model, norm = _sb3_model(algo, cfg, vec_env)

    class Checks(BaseCallback):
        def _on_step(self) -> bool:
            clock.check(SB3Policy(self.model, norm, spec), specs)
            return not clock.stop()

    total, first = cfg["total_timesteps"], True
    while True:   # a calibration that was slow must not end SB3's run before the budget
        model.learn(total_timesteps=total, callback=Checks(), reset_num_timesteps=first)
        if clock.stop():
            break
        first = False   # go on past the schedule's end (DQN: at exploration_final_eps)
        total = rules.timesteps_for_budget(model.num_timesteps, clock.train_s(), budget - clock.train_s(),
                                           cfg["n_envs"])
    clock.check(SB3Policy(model, norm, spec), specs, force=True)
    model.get_env().close()
    return {"curve": clock.curve, "train_s": clock.train_s(), "steps": int(model.num_timesteps)}


def _row(name: str, r: dict) -> str:
    top, t_top = rules.best(r["curve"])
    return (f"| {name:<9} | {top:>12.3f} | {t_top:>12.1f} | {r['train_s']:>8.1f} | {r['steps']:>10} | "
            f"{r['steps'] / max(r['train_s'], 1e-9):>8.0f} |")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--budget", type=float, default=300.0, help="wall seconds of training per run (default 300)")
    p.add_argument("--quick", action="store_true", help="30 s per run, 3 s calibration")
    p.add_argument("--algos", nargs="+", choices=("ppo", "dqn"), default=["ppo", "dqn"])
    p.add_argument("--vec-env", choices=("dummy", "subproc"), default="dummy", help="SB3's VecEnv class")
    p.add_argument("--sb3", nargs="*", default=[], metavar="KEY=VALUE",
                   help="change a hyperparameter of SB3's zoo entry, e.g. dqn.gradient_steps=-1 (sensitivity runs; recorded in the output)")
    p.add_argument("--ours", nargs="*", default=None, metavar="KEY=VALUE",
                   help="ours' changes to the shipped config, e.g. ppo.epochs=8 (sensitivity runs; recorded "
                        "in the output; default OURS_TUNED: none)")
    p.add_argument("--no-progress", action="store_true")
    add_out(p)
    a = p.parse_args(argv)
    if not a.budget > 0:
        p.error(f"--budget: must be > 0 seconds, got {a.budget}")
    try:
        changes = rules.parse_changes(a.sb3)
        for algo in changes:   # an unknown key fails here, before any training
            rules.sb3_hyperparameters(algo, 1, (1,), 1, changes[algo])
    except ValueError as err:
        p.error(f"--sb3: {err}")
    try:
        ours = OURS_TUNED if a.ours is None else rules.parse_changes(a.ours)
        for algo in a.algos:
            shipped_config(algo, ours[algo])
    except ValueError as err:
        p.error(f"--ours: {err}")
    return run(a.out, lambda: _main(a, changes, ours), argv)


def _main(a, changes, ours) -> int:
    budget, calib_s = (30.0, 3.0) if a.quick else (a.budget, min(10.0, 0.05 * a.budget))
    torch.set_num_threads(1)
    # the first torch optimizer imports torch._dynamo (~1 s, once per process): paid here, off
    # both clocks, as SB3's own imports are
    torch.optim.Adam([torch.zeros(1, requires_grad=True)])
    import stable_baselines3
    specs = held_out_specs(training_source(ACTION_SET), VAL_MAPS, VAL_SEED)
    out = {"speedup_vs_sb3": {}, "level": {}, "sb3_s_to_best": {}, "ours_s_to_level": {}, "speedup_at": {},
           "best_success": {}, "s_to_best": {}, "steps": {}, "budget_s": budget, "obs_mode": "local",
           "n_uavs": 1, "val_maps": VAL_MAPS, "val_seed": VAL_SEED, "vec_env": a.vec_env, "sb3_config": {}, "ours_config": {},
           "versions": {"stable_baselines3": stable_baselines3.__version__, "torch": torch.__version__,
                        "gymnasium": gym.__version__, "python": platform.python_version()}}
    table = []
    for algo in a.algos:
        ours_cfg = shipped_config(algo, ours[algo])
        steps, secs = calibrate_sb3(algo, ours_cfg["n_envs"], ours_cfg["hidden"], a.vec_env, calib_s, changes[algo])
        cfg = rules.sb3_hyperparameters(algo, ours_cfg["n_envs"], ours_cfg["hidden"],
                                        rules.timesteps_for_budget(steps, secs, budget, ours_cfg["n_envs"]),
                                        changes[algo])
        print(f"sb3 {algo} config (calibration: {steps} steps in {secs:.1f} s): {json.dumps(cfg)}")
        runs = {}
        for side in ("ours", "sb3"):
            with tqdm(total=budget, desc=f"{side} {algo}", unit="s", disable=a.no_progress, leave=False) as bar:
                runs[side] = (run_ours(algo, specs, budget, bar, ours[algo]) if side == "ours"
                              else run_sb3(algo, cfg, specs, budget, a.vec_env, bar))
            print(f"{side} {algo}: curve {runs[side]['curve']}")
        print(f"ours {algo} config ({SHIPPED[algo]}.json, 1 UAV per map, changed {json.dumps(ours[algo])}): "
              f"{json.dumps(runs['ours']['config'])}")
        race = rules.speedup(runs["sb3"]["curve"], runs["ours"]["curve"])
        table += [_row(f"ours {algo}", runs["ours"]), _row(f"sb3 {algo}", runs["sb3"])]
        out["speedup_vs_sb3"][algo] = None if race["speedup"] is None else round(race["speedup"], 2)
        out["level"][algo], out["sb3_s_to_best"][algo] = race["level"], race["sb3_s"]
        out["ours_s_to_level"][algo] = race["ours_s"]
        out["speedup_at"][algo] = rules.speedups_at(runs["sb3"]["curve"], runs["ours"]["curve"], LEVELS)
        for side, r in runs.items():
            top, t_top = rules.best(r["curve"])
            out["best_success"][f"{side}_{algo}"], out["s_to_best"][f"{side}_{algo}"] = top, t_top
            out["steps"][f"{side}_{algo}"] = r["steps"]
        out["sb3_config"][algo] = cfg
        out["ours_config"][algo] = {"shipped": SHIPPED[algo], "changed": ours[algo]}
        print(f"  {algo}: SB3 best {race['level']:.3f} after {race['sb3_s']} s; ours there after "
              f"{race['ours_s']} s: speedup {out['speedup_vs_sb3'][algo]}x (target >= 5); at each level "
              f"SB3 reached: {out['speedup_at'][algo]}")
    print("| run       | best success | s to best    | train s  | steps      | steps/s  |")
    print("|-----------|--------------|--------------|----------|------------|----------|")
    print("\n".join(table))
    out["seeds"] = by_role(training=[0], tuning=[VAL_SEED])   # both trainers' seed 0; the checks' maps
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())

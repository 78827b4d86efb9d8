"""Training speed (issue 4): our PPO and DQN from scratch vs Stable-Baselines3 on the same task.

Task: one UAV, 16x16, density 0.15, A8, T_max 200, goal = the disaster region. Success is
always measured the same way, for ours and SB3 alike: the greedy policy on all 100 validation
maps (VAL_SEED, never trained on), checked after 0.2 s of training, then every max(0.2 s,
10 % of the time so far). seconds_to_095 = training wall seconds (env/map-pool set-up
included, the evaluations themselves excluded) at the first check with success >= 0.95 on
those 100 held-out maps. Our DQN reports every 256 transitions (log_every; 8 vector steps)
so its checks fall close to the schedule, as SB3's per-step callback does.
  ours  core.ppo / core.dqn on the vectorized batch world (default steps, capped at the budget)
  sb3   stable_baselines3 PPO and DQN (default hyperparameters, MlpPolicy 64x64) on the
        project's Gymnasium env sim_world.core.gym_env.UavNavEnv, with the same reward
        weights and the same potential-based shaping as ours (a wrapper), each trained for
        the same wall budget (300 s; --quick: 45 s)
Pass: ours reach success >= 0.95 within 5 min, at least 5x sooner than SB3 (SB3 never
reaching it counts as the budget), and end at least at SB3's success.
Last line JSON: seconds_to_095 {ppo, dqn}, sb3_seconds_to_095, sb3_success_same_time {ppo, dqn},
ours_success_same_time {ppo, dqn}, budget_s, sb3_version.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

_ROOT = pathlib.Path(__file__).resolve().parents[1]
for pkg in ("sim_world", "planner_node", "uav_agent"):
    sys.path.insert(0, str(_ROOT / "src" / pkg))

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402

from sim_world.core.config import ScenarioConfig  # noqa: E402
from sim_world.core.observation import OBS_DIM  # noqa: E402
from sim_world.core.reward import geodesic_distance  # noqa: E402
from uav_agent.core.envs import TRAIN_WEIGHTS  # noqa: E402
from uav_agent.core.evaluation import VAL_SEED, evaluate_policy, held_out_specs  # noqa: E402
from uav_agent.core.policy import policy_from_network  # noqa: E402
from uav_agent.core.training import train, training_source  # noqa: E402

ACTION_SET = 8
VAL_MAPS = 100
CHECK_EVERY = 0.2  # s of training between success checks (both sides)


class Clock:
    """Training wall time with the evaluations taken out; success checks after `every` s, then
    every max(every, 10 % of the time so far): fine early, cheap late, one rule for both."""

    def __init__(self, every: float):
        self.t0, self.paused, self.every, self.next = time.perf_counter(), 0.0, every, every
        self.curve, self.first_095 = [], None

    def train_s(self) -> float:
        return time.perf_counter() - self.t0 - self.paused

    def check(self, policy, specs, force=False) -> None:
        if not force and self.train_s() < self.next:
            return
        s = self.train_s()
        t = time.perf_counter()
        succ = evaluate_policy(policy, specs=specs)["success"][0]
        self.paused += time.perf_counter() - t
        self.next = s + max(self.every, 0.1 * s)
        self.curve.append((round(s, 2), succ))
        if self.first_095 is None and succ >= 0.95:
            self.first_095 = s


def run_ours(algo: str, specs, budget: float, every: float) -> dict:
    clock = Clock(every)
    meta_net = {}

    def cb(row, net):
        meta = {"algo": algo, "action_set": ACTION_SET, "obs_dim": OBS_DIM, "hidden": [64, 64],
                "activation": "tanh" if algo == "ppo" else "relu"}
        meta_net["m"] = meta
        clock.check(policy_from_network(net, meta), specs)

    def stop(row, net):
        return clock.train_s() >= budget

    extra = {"log_every": 256} if algo == "dqn" else {}  # callbacks only, not the learning
    net, hist, meta = train(algo, training_source(ACTION_SET), seed=0, callback=cb, stop=stop, **extra)
    clock.check(policy_from_network(net, meta), specs, force=True)
    return {"seconds_to_095": clock.first_095, "final_success": clock.curve[-1][1],
            "train_s": clock.train_s(), "curve": clock.curve}


class ShapedReward(gym.Wrapper):
    """Adds ours' potential-based shaping F = c (gamma phi' - phi), phi = -BFS distance."""

    def step(self, action):
        w = self.env.unwrapped.world
        d0 = float(geodesic_distance(w)[0, 0])
        obs, r, term, trunc, info = self.env.step(action)
        d1 = 0.0 if info["reached"] else float(min(geodesic_distance(w)[0, 0], 64))
        r += TRAIN_WEIGHTS.shaping * (TRAIN_WEIGHTS.gamma * -d1 + d0)
        return obs, r, term, trunc, info


class SB3Policy:
    def __init__(self, model):
        self.model, self.action_set, self.obs_dim = model, ACTION_SET, OBS_DIM

    def act(self, obs):
        return np.asarray(self.model.predict(obs, deterministic=True)[0], dtype=np.int64)


def run_sb3(algo: str, specs, budget: float, every: float) -> dict:
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from sim_world.core.gym_env import UavNavEnv
    from sim_world.core.reward import RewardWeights

    weights = RewardWeights(**{k: getattr(TRAIN_WEIGHTS, k) for k in
                               ("w_succ", "w_step", "w_col", "w_energy", "w_restricted")})
    cfg = ScenarioConfig(n_uavs=1, action_set=ACTION_SET, start_mode="random", seed=0)
    clock = Clock(every)

    class Cb(BaseCallback):
        def _on_step(self) -> bool:
            clock.check(SB3Policy(self.model), specs)
            return clock.train_s() < budget

    n_envs = 8 if algo == "ppo" else 1
    env = make_vec_env(lambda: ShapedReward(UavNavEnv(cfg, ACTION_SET, weights)), n_envs=n_envs, seed=0)
    cls = PPO if algo == "ppo" else DQN
    model = cls("MlpPolicy", env, seed=0, verbose=0, device="cpu",
                policy_kwargs={"net_arch": [64, 64]})
    model.learn(total_timesteps=10**9, callback=Cb())
    clock.check(SB3Policy(model), specs, force=True)
    return {"seconds_to_095": clock.first_095, "final_success": clock.curve[-1][1],
            "train_s": clock.train_s(), "steps": int(model.num_timesteps), "curve": clock.curve}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--budget", type=float, default=300.0, help="wall seconds per training")
    p.add_argument("--quick", action="store_true", help="45 s budget")
    a = p.parse_args(argv)
    budget = 45.0 if a.quick else a.budget
    torch.set_num_threads(1)
    # the first torch optimizer imports torch._dynamo (~1 s, once per process): pay it here, off
    # every clock, as SB3's own imports are paid before its clock starts
    torch.optim.Adam([torch.zeros(1, requires_grad=True)])
    import stable_baselines3
    specs = held_out_specs(ScenarioConfig(n_uavs=1, action_set=ACTION_SET), VAL_MAPS, VAL_SEED)
    out = {"seconds_to_095": {}, "sb3_seconds_to_095": {}, "sb3_success_same_time": {},
           "ours_success_same_time": {}, "budget_s": budget, "sb3_version": stable_baselines3.__version__}
    ok = True
    for algo in ("ppo", "dqn"):
        ours = run_ours(algo, specs, budget, every=CHECK_EVERY)
        print(f"ours {algo}: 0.95 after {ours['seconds_to_095']} s, final success {ours['final_success']:.3f} "
              f"after {ours['train_s']:.1f} s; curve {ours['curve'][:8]} ...")
        sb3 = run_sb3(algo, specs, budget, every=CHECK_EVERY)
        print(f"sb3  {algo}: 0.95 after {sb3['seconds_to_095']} s, success {sb3['final_success']:.3f} after "
              f"{sb3['train_s']:.1f} s, {sb3['steps']} steps; curve {sb3['curve']}")
        t_ours, t_sb3 = ours["seconds_to_095"], sb3["seconds_to_095"]
        out["seconds_to_095"][algo] = None if t_ours is None else round(t_ours, 2)
        out["sb3_seconds_to_095"][algo] = None if t_sb3 is None else round(t_sb3, 2)
        out["sb3_success_same_time"][algo] = sb3["final_success"]
        out["ours_success_same_time"][algo] = ours["final_success"]
        speedup = None if t_ours is None else (t_sb3 if t_sb3 is not None else budget) / t_ours
        passed = (t_ours is not None and t_ours <= 300 and speedup >= 5
                  and ours["final_success"] >= sb3["final_success"])
        ok &= passed
        print(f"  {algo}: speedup to 0.95 >= {speedup if speedup is None else round(speedup, 1)}x "
              f"[{'PASS' if passed else 'FAIL'}]")
    out["all_targets_met"] = bool(ok)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())

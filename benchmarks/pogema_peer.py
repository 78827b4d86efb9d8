"""POGEMA agent-steps/s, run by env_throughput.py under the peers venv (requirements-peers.txt).

One pogema_v0 env as its users run it: random actions, obs (3 x (2R+1)^2 per agent) and
rewards from each step, reset at episode end inside the timing; on_target "nothing" keeps all
N agents acting (an agent-step is one agent advanced one tick, as on our side).
Usage: python pogema_peer.py --agents N --radius R --size G --density D --seconds S
Prints one JSON line {"agents", "agent_steps_per_s", "version"}.
"""
import argparse
import json
import time

import numpy as np
import pogema
from pogema import GridConfig, pogema_v0


def main() -> None:
    ap = argparse.ArgumentParser()
    for name, kind in (("agents", int), ("radius", int), ("size", int), ("density", float),
                       ("seconds", float), ("t_max", int)):
        ap.add_argument("--" + name.replace("_", "-"), type=kind, required=name != "t_max", default=200)
    a = ap.parse_args()
    env = pogema_v0(GridConfig(num_agents=a.agents, size=a.size, density=a.density, obs_radius=a.radius,
                               max_episode_steps=a.t_max, on_target="nothing", seed=0))
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    acts = rng.integers(0, env.action_space.n, (256, a.agents)).tolist()
    steps, t0, k = 0, time.perf_counter(), 0
    while time.perf_counter() - t0 < a.seconds:
        _, _, term, trunc, _ = env.step(acts[k % 256])
        k += 1
        steps += a.agents
        if all(term) or all(trunc):
            env.reset()
    rate = steps / (time.perf_counter() - t0)
    print(json.dumps({"agents": a.agents, "agent_steps_per_s": rate, "version": pogema.__version__}))


if __name__ == "__main__":
    main()

"""`evaluate`: Success, ReachSteps, Coll (event/step), EnergyLeft of a policy, mean ± std.

  evaluate --maps 500                                    # ppo8_local (the default) on held-out maps
  evaluate --policy runs/ppo4.pt --grid 20 --density 0.25
  evaluate --scenario src/sim_world/sim_world/data/scenarios/   # FILE or FOLDER
  evaluate --policy dqn8_local --guidance GA_ACO         # steer by the planner's waypoints
  evaluate --policy greedy_direction --guidance GA_ACO   # the hand-written rule on the same routes
  evaluate --policy ppo8_oracle                          # the BFS oracle's reference checkpoint
  evaluate --policy ppo8_local --obs-mode local --obs-radius 3   # refused unless the checkpoint reads that
--seed: an evaluation seed (default EVAL_SEED) or a tuning one (uav_crowd_common.seeds); a
training seed is refused, so no evaluated map is ever a training map. A fixed-map scenario file is flown
--maps times (only its stressor draws change).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import pickle
import sys
import zipfile

from uav_crowd_common.cli import USER_ERRORS, add_debug, guarded
from uav_crowd_common.seeds import EVAL_SEED, require_or_exit

from .core.evaluation import evaluate_policy, specs_from_source
from .core.mission import LOOKAHEAD
from .core.policy import DEFAULT_POLICY, fit_spec, load_policy
from sim_world.core.observation import MODES


def _scenario_specs(path: str, policy, n_maps: int, seed: int) -> list:
    from sim_world.core.scenario import FixedMap
    from sim_world.core.scenario_io import load_scenarios
    p = pathlib.Path(path)
    sources = load_scenarios(p)
    specs = []
    for src in sources:
        if isinstance(src, FixedMap):
            src = dataclasses.replace(src, config=src.config.replace(action_set=policy.action_set))
        else:
            src = src.replace(action_set=policy.action_set)
        specs += specs_from_source(src, n_maps, seed)
    return specs


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="evaluate", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", default=DEFAULT_POLICY, help="a shipped name or baseline (policy.POLICY_NAMES) or a checkpoint path")
    p.add_argument("--maps", type=int, default=500, help="held-out maps (per scenario file)")
    p.add_argument("--grid", type=int, default=16)
    p.add_argument("--density", type=float, default=0.15)
    p.add_argument("--t-max", type=int, default=200)
    p.add_argument("--n-uavs", type=int, default=1)
    p.add_argument("--scenario", help="scenario FILE or FOLDER (overrides --grid/--density)")
    p.add_argument("--seed", type=int, default=EVAL_SEED, help=f"an evaluation or tuning seed (default {EVAL_SEED})")
    p.add_argument("--guidance", default=None, help="planner algorithm for waypoints (GA_ACO, ASTAR, ...)")
    p.add_argument("--lookahead", type=int, default=None,
                   help="waypoint cells ahead on the route (default: mission.LOOKAHEAD of the policy's mode)")
    p.add_argument("--obs-mode", choices=MODES, default=None,
                   help="the observation wanted (default: the checkpoint's); another is refused")
    p.add_argument("--obs-radius", type=int, default=None, help="the local window radius R wanted")
    p.add_argument("--json", action="store_true", help="print only the JSON line")
    add_debug(p)
    a = p.parse_args(argv)
    require_or_exit("evaluate", ("evaluation", "tuning"), [a.seed], "--seed")
    # a checkpoint that is not one fails in torch.load (unpickling, zip) or in load_state_dict
    bad_checkpoint = (pickle.UnpicklingError, zipfile.BadZipFile, RuntimeError)
    return guarded("evaluate", lambda: _run(a), a.debug, (*USER_ERRORS, *bad_checkpoint))


def _run(a) -> int:
    policy = load_policy(a.policy)
    fit_spec(policy, policy.action_set, a.obs_mode, a.obs_radius)   # a checkpoint that does not fit: refused
    if a.lookahead is None:
        a.lookahead = LOOKAHEAD[policy.obs_spec.mode]
    if a.scenario:
        res = evaluate_policy(policy, specs=_scenario_specs(a.scenario, policy, a.maps, a.seed),
                              guidance=a.guidance, lookahead=a.lookahead)
    else:
        from sim_world.core.config import ScenarioConfig
        cfg = ScenarioConfig(grid_size=a.grid, obstacle_density=a.density, t_max=a.t_max, n_uavs=a.n_uavs)
        res = evaluate_policy(policy, cfg, a.maps, a.seed, guidance=a.guidance, lookahead=a.lookahead)
    summary = {k: v for k, v in res.items() if k != "per_episode"}
    if not a.json:
        print(f"{a.policy}: {summary['episodes']} UAV episodes, guidance={a.guidance}")
        for k in ("success", "reach_steps", "reach_ratio", "coll", "energy_left"):
            print(f"  {k:12s} {summary[k][0]:.4f} ± {summary[k][1]:.4f}")
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())

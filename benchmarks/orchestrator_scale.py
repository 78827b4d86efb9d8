"""The orchestrator alone toward city scale: its work per tick with 1,000 and 5,000 UAVs.

In-process, no ROS: the edge orchestrator's lockstep facade (edge_orchestrator.core.lockstep,
what the node and the runner drive) in operations mode, "proposed" (rep-gated ACO dispatch,
Eq. 13's energy rule over whole trips), on a GRID x GRID map of the paper's density (the
batteries scaled with the map's side, ENERGY_BUDGET) with a
Poisson stream of RATE_PER_UAV x N tasks a tick. Stand-in UAVs fly one cell a tick straight
at their goal (the world's physics is not the orchestrator's work), keep a full battery and
deliver on arrival; each tick each sends a signed status (and an outcome when it arrives),
signed outside the timer. Timed per tick, as the node spends it: taking the messages
(offer, offer_tick) and applying the tick (apply: signatures, settlement by Eqs. 2-4,
deadlines, dispatch_round by Eqs. 10-13). Prints per N the median and p95 ms per tick and
the share of apply in dispatch; the last line is JSON with orchestrator_ms_per_tick.{N}
(issue 28's target: N = 5,000 at most 100 ms; a scenario holds at most 4,096 UAVs,
sim_world.core.config, and a 64 x 64 map of the paper's density about 3,480, so the default fleets are 1,000 and 3,000).

    python benchmarks/orchestrator_scale.py [--uavs 1000,3000] [--ticks 60] [--results FILE]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import results_out  # noqa: E402
from uav_crowd_common.seeds import by_role, require_or_exit  # noqa: E402

GRID = 64             # the largest map a scenario takes (sim_world.core.config.MAX_GRID)
ENERGY_BUDGET = 400.0 # move units: the paper's 100 on 16 x 16, scaled with the map's side
RATE_PER_UAV = 0.02   # tasks a tick per UAV: a 5,000-UAV fleet gets 100 a tick
WARMUP = 10           # ticks left out (the first dispatch rounds fill the fleet)


def build(n: int, seed: int, ticks: int):
    """(LockstepEpisode, spec, participants) of an operations run of n UAVs."""
    from edge_orchestrator.core.credentials import CredentialAuthority, make_throwaway_secret
    from edge_orchestrator.core.lockstep import open_episode
    from edge_orchestrator.core.messages import Participant
    from edge_orchestrator.core.registry import OwnerKind, UavProfile
    from sim_world.core.operations import energy_rule
    from sim_world.core.scenario import sample_episode
    from sim_world.core.scenario_io import default_scenario
    from uav_crowd_common.names import agent_name
    from uav_crowd_eval.methods import get_method
    from uav_crowd_eval.operations import OPS_DEFAULTS, operations_scenario

    sc = operations_scenario(default_scenario().replace(n_uavs=n, grid_size=GRID, energy_budget=ENERGY_BUDGET,
                                                        **OPS_DEFAULTS),
                             RATE_PER_UAV * n, ticks)
    spec = sample_episode(sc, seed, 0)
    authority = CredentialAuthority(make_throwaway_secret())
    config = get_method("proposed").orchestrator_config(spec.config)
    # the registry's bound (OrchestratorConfig.max_uavs, 1,000 by default) raised to the fleet
    config = dataclasses.replace(config, max_uavs=max(config.max_uavs, n))
    ep = open_episode(config, authority, seed, 0)
    ep.operations = True
    ep.orch.use_energy(energy_rule(spec))
    people = []
    for i, u in enumerate(spec.uavs):
        p = Participant(authority.issue(agent_name(i), 0.0))
        ep.orch.register(p.uav_id, UavProfile(OwnerKind(u.owner_kind), u.payload_capacity, u.energy_capacity,
                                              u.rep_prior), p.credential.token, 0.0)
        people.append(p)
    return ep, spec, people


def run(n: int, seed: int, ticks: int) -> dict:
    from edge_orchestrator.core.lockstep import TickUav
    from edge_orchestrator.core.messages import outcome_body, status_body
    from sim_world.core.lockstep import submission
    from sim_world.core.operations import arriving

    t0 = time.perf_counter()
    ep, spec, people = build(n, seed, ticks)
    built = time.perf_counter() - t0
    dispatch = ep.orch.dispatch_round = Stopwatch(ep.orch.dispatch_round)   # its share of apply
    cells = np.array(spec.starts, dtype=np.int64).reshape(-1, 2)
    held = [None] * n        # (task_id, goal, steps) per UAV
    per_tick, dispatch_share, settled, dispatched = [], [], 0, 0
    for t in range(ticks):
        ended, msgs = [False] * n, []
        for i, p in enumerate(people):
            task = held[i]
            if task is not None:
                tid, goal, steps = task
                cells[i] += np.sign(np.asarray(goal) - cells[i])
                held[i] = task = (tid, goal, steps + 1)
                if tuple(cells[i]) == goal:
                    ended[i] = True
            base = dict(uav_id=p.uav_id, episode=0, tick=t, cell=tuple(cells[i]), energy=1.0)
            if ended[i]:
                tid, _, steps = task
                msgs.append(("status", p.sign(status_body(**base, payload=0.0, available=True, task_id=tid))))
                msgs.append(("outcome", p.sign(outcome_body(uav_id=p.uav_id, episode=0, tick=t, task_id=tid,
                                                            success=True, collision=False, dropout=False,
                                                            steps=steps, energy_used=0.0, distance=float(steps)))))
                held[i] = None
            msgs.append(("status", p.sign(status_body(**base, payload=0.0, available=True,
                                                      task_id=held[i][0] if held[i] else None))))
        tick_uavs = [TickUav(p.uav_id, True, ended[i], tuple(int(v) for v in cells[i]), 1.0)
                     for i, p in enumerate(people)]
        subs = [submission(task) for task in arriving(spec, t)]
        start = time.perf_counter()
        for s in subs:   # the world's SubmitTask calls of this tick
            ep.orch.submit_task(s["task_id"], s["goal"], s["urgency"], s["payload_req"], s["deadline_tick"] - t,
                                s["value"], float(t), region_radius=s["region_radius"])
        for kind, env in msgs:
            ep.offer(t, env.uav_id, kind, env.seq, env)
        ep.offer_tick(t, tick_uavs, 0, 0)
        applied = time.perf_counter()
        d0 = dispatch.s
        res = ep.apply()
        end = time.perf_counter()
        if res.rejected:
            raise SystemExit(f"N={n} tick {t}: {len(res.rejected)} messages refused, e.g. {res.rejected[0]}")
        if res.done:
            break
        if t >= WARMUP:
            per_tick.append((end - start) * 1e3)
            dispatch_share.append((dispatch.s - d0) / max(end - applied, 1e-9))
        settled += sum(ended)
        pool = ep.orch.pool.tasks
        for uav_id, _tid in res.withdrawals:
            held[int(uav_id.rsplit("_", 1)[1])] = None
        for x in res.assignments:
            held[int(x.uav_id.rsplit("_", 1)[1])] = (x.task_id, tuple(int(v) for v in pool[x.task_id].goal), 0)
            dispatched += 1
    per_tick.sort()
    return {"uavs": n, "ticks_timed": len(per_tick), "build_s": round(built, 1),
            "ms_per_tick_median": round(statistics.median(per_tick), 1),
            "ms_per_tick_p95": round(per_tick[int(0.95 * (len(per_tick) - 1))], 1),
            "dispatch_share_of_apply": round(statistics.median(dispatch_share), 3),
            "dispatched": dispatched, "delivered": settled,
            "busy_at_end": sum(h is not None for h in held)}


class Stopwatch:
    """A callable that counts the seconds spent in the one it wraps."""

    def __init__(self, fn):
        self.fn, self.s = fn, 0.0

    def __call__(self, *args, **kwargs):
        t = time.perf_counter()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.s += time.perf_counter() - t


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--uavs", default="1000,3000", help="comma-separated fleet sizes (a 64 x 64 map holds about 3,480)")
    p.add_argument("--ticks", type=int, default=60)
    p.add_argument("--seed", type=int, default=1_000_100, help="an evaluation seed (default 1,000,100)")
    p.add_argument("--results", metavar="FILE", default=None, help="also write the output into FILE with its manifest entry")
    a = p.parse_args(argv)
    require_or_exit("orchestrator_scale", "evaluation", [a.seed], "--seed")
    try:
        fleets = [int(x) for x in a.uavs.split(",") if x.strip()]
    except ValueError:
        fleets = []
    if not fleets or min(fleets) < 1:
        print(f"error: --uavs: comma-separated positive fleet sizes, got {a.uavs!r}", file=sys.stderr)
        return 2
    if a.ticks <= WARMUP + 1:
        print(f"error: --ticks: more than {WARMUP + 1} (the first {WARMUP} are not timed), got {a.ticks}", file=sys.stderr)
        return 2
    return results_out.run(a.results, lambda: _scale(a, fleets), argv)


def _scale(a, fleets) -> int:
    from sim_world.core.config import ConfigError

    rows = {}
    for n in fleets:
        try:
            rows[n] = r = run(n, a.seed, a.ticks)
        except ConfigError as err:   # a fleet the map cannot hold, say
            print(f"error: --uavs {n}: {err}", file=sys.stderr)
            return 2
        print(json.dumps(r), flush=True)
    print(json.dumps({"orchestrator_ms_per_tick": {str(n): r["ms_per_tick_median"] for n, r in rows.items()},
                      "target_ms": 100, "seeds": by_role(evaluation=[a.seed]), "grid": GRID,
                      "tasks_per_tick_per_uav": RATE_PER_UAV}))
    return 0


if __name__ == "__main__":
    sys.exit(main())

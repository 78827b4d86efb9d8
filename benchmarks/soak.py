"""Soak: the whole system in operations mode for a long run; is the crowd still on duty?

Launches `uav_crowd_bringup.launcher --operations` (every node its own process, signed),
samples each node's RSS (/proc) every --sample-s seconds, then reads the recording and prints
per window of 1,000 ticks: dispatches, deliveries, deadline misses, utilisation (tasks held
per UAV, over the window's task pool views), the payments' Gini at its end (Eq. 6, from the
ledger), the UAVs that took no task though alive and ungated (rep >= the gate's threshold),
live UAVs, losses by cause
(sim_world.core.operations.loss_cause), RSS per node, bytes per tick per topic, the median
tick. Its last line is JSON (issue 29): energy_losses, dispatch_ratio_last_over_first,
live_uavs_last_window, gini, deadline_miss, rss_growth.{node} (RSS at the end over RSS at tick
1,000, minus 1), bytes_per_tick_growth and tick_time_growth (the last window's over the
second's, the first after warm-up), saturation (deliveries over arrivals, the last window).

    python benchmarks/soak.py --uavs 10 --rate 0.5 --ticks 6000 [--hours H] [--seed S]
--hours H runs H hours instead, at the tick rate TICKS_PER_HOUR of a 10-UAV launch here.
"""
from __future__ import annotations

import argparse
import bisect
import collections
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import results_out  # noqa: E402
from process_cpu import descendants, kind  # noqa: E402
from uav_crowd_common.seeds import by_role, require_or_exit  # noqa: E402

WINDOW = 1000
TICKS_PER_HOUR = 50_000   # ~0.07 s a tick: 6,000 ticks of 10 UAVs took 7 minutes (issue 29)
REP_THRESHOLD = 0.3       # DispatchParams.rep_threshold: below it a UAV is gated


def rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


class Sampler(threading.Thread):
    """(monotonic ns, {node: RSS MB}) every period s of the launch's node processes."""

    def __init__(self, root: int, period: float):
        super().__init__(daemon=True)
        self.root, self.period, self.samples, self.stop = root, period, [], threading.Event()

    def run(self) -> None:
        while not self.stop.wait(self.period):
            named, agents = {}, []
            for pid, (_cpu, cmd) in sorted(descendants(self.root).items()):
                k = kind(cmd)
                try:
                    mb = rss_mb(pid)
                except OSError:
                    continue
                if k.startswith("agent"):
                    agents.append(mb)
                elif k in ("world_node", "orchestrator", "viz", "planner", "launcher"):
                    named[k.replace("_node", "")] = named.get(k.replace("_node", ""), 0.0) + mb
            if agents:
                named["agents_max"] = max(agents)
            self.samples.append((time.time_ns(), named))


def windows_of(ticks: list, log_times: list, t: int) -> int:
    """The window of the message logged at t (by the last WorldTick logged before it)."""
    i = bisect.bisect_right(log_times, t) - 1
    return max(ticks[i], 0) // WINDOW if i >= 0 else 0


def read(bag: str, unreliable) -> dict:
    from sim_world.core.lockstep import UavView
    from sim_world.core.operations import loss_cause
    from sim_world.recording.bagio import iter_raw_messages
    from sim_world.recording.recorder import import_message_type
    from rclpy.serialization import deserialize_message
    from uav_crowd_common import names

    W = collections.defaultdict(lambda: collections.defaultdict(float))
    per_uav = collections.defaultdict(collections.Counter)
    seen, tick_log, tick_no = {}, [], []
    live, losses = {}, collections.defaultdict(collections.Counter)
    classes = {}
    wanted = {names.WORLD_TICK, names.ORCH_ASSIGNMENTS, names.ORCH_TASKS}
    for m in iter_raw_messages(bag):
        w = windows_of(tick_no, tick_log, m.log_time)
        W[w]["bytes:" + m.topic] += len(m.data)
        if m.topic not in wanted:
            continue
        cls = classes.get(m.type_name) or classes.setdefault(m.type_name, import_message_type(m.type_name))
        msg = deserialize_message(m.data, cls)
        if m.topic == names.WORLD_TICK:
            tick_log.append(m.log_time)
            tick_no.append(int(msg.tick))
            w = int(msg.tick) // WINDOW
            W[w]["ticks"] += 1
            W[w].setdefault("tick_times", [])
            for i, u in enumerate(msg.uavs):
                live[u.uav_id] = bool(u.alive)
                cause = loss_cause(UavView((u.cell.x, u.cell.y), u.energy, u.in_contact, u.alive, u.active,
                                           u.reached, u.delivery_failed, u.collided, u.crashed,
                                           u.out_of_energy, u.dropped), bool(unreliable[i]))
                if cause:
                    losses[w][cause] += 1
            W[w]["live"] = sum(live.values())
            W[w]["alive"] = dict(live)
        elif m.topic == names.ORCH_ASSIGNMENTS:
            w = int(msg.tick) // WINDOW
            W[w]["dispatches"] += len(msg.assignments)
            for a in msg.assignments:
                per_uav[w][a.uav_id] += 1
        else:   # the task pool view: a task's first finished state is its fate
            w = int(msg.tick) // WINDOW
            W[w]["pool_views"] += 1   # utilisation: held tasks (assigned, in progress) per view
            W[w]["held"] += sum(int(t.state) in (1, 2) for t in msg.tasks)
            for t in msg.tasks:
                s = int(t.state)
                if t.task_id not in seen:
                    seen[t.task_id] = None
                if s in (3, 4, 6) and seen[t.task_id] is None:   # TASK_COMPLETED, FAILED, EXPIRED
                    seen[t.task_id] = s
                    W[w]["delivered" if s == 3 else "missed"] += 1
    for i in range(1, len(tick_log)):
        W[tick_no[i] // WINDOW]["tick_times"].append((tick_log[i] - tick_log[i - 1]) / 1e6)
    return {"windows": W, "per_uav": per_uav, "losses": losses, "tick_log": tick_log, "tick_no": tick_no}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--uavs", type=int, default=10)
    p.add_argument("--rate", type=float, default=0.5, help="lambda, tasks per tick")
    p.add_argument("--ticks", type=int, default=6000)
    p.add_argument("--hours", type=float, default=None, help="run about H hours instead of --ticks")
    p.add_argument("--seed", type=int, default=1_000_100, help="an evaluation seed (default 1,000,100)")
    p.add_argument("--out", default=None, help="folder for the recording (default: a temporary one)")
    p.add_argument("--sample-s", type=float, default=10.0, help="RSS sample period, s")
    p.add_argument("--domain-id", type=int, default=None)
    p.add_argument("--read", action="store_true", help="read the run already in --out again (no launch)")
    p.add_argument("--results", metavar="FILE", default=None,
                   help="also write the output into FILE (e.g. docs/results/soak.txt) with its MANIFEST.json entry")
    a = p.parse_args(argv)
    require_or_exit("soak", "evaluation", [a.seed], "--seed")
    return results_out.run(a.results, lambda: _soak(a), argv)


def _soak(a) -> int:
    ticks = int(a.hours * TICKS_PER_HOUR) if a.hours is not None else a.ticks
    if ticks < 2 * WINDOW:
        print(f"error: --ticks: at least {2 * WINDOW} (two windows), got {ticks}", file=sys.stderr)
        return 2
    out = Path(a.out or tempfile.mkdtemp(prefix="soak_"))
    out.mkdir(parents=True, exist_ok=True)
    bag = out / "soak.mcap"
    cmd = [sys.executable, "-m", "uav_crowd_bringup.launcher", "--uavs", str(a.uavs), "--operations",
           "--rate", str(a.rate), "--duration", str(ticks), "--seed", str(a.seed), "--record", str(bag),
           "--force", "--param", "all:tick_timeout_s=40.0", "--param", "all:first_tick_timeout_s=60.0",
           "--param", "all:planner_timeout_s=30"]
    if a.domain_id is not None:
        cmd += ["--domain-id", str(a.domain_id)]
    samples = []
    if a.read:
        samples = [tuple(x) for x in json.loads((out / "rss.json").read_text())]
        wall = json.loads((out / "rss.json").with_name("wall.json").read_text())
    else:
        rc, wall = launch(cmd, out, a.sample_s, samples)
        if rc != 0:
            return rc
    from sim_world.core.scenario import sample_episode
    from sim_world.core.scenario_io import load_scenario

    spec = sample_episode(load_scenario(str(out / "soak.operations.yaml")), a.seed, 0)
    data = read(str(bag), spec.unreliable)
    ops = json.loads((out / "soak.operations.jsonl").read_text().splitlines()[-1])
    data["rep"], data["paid"] = reps(out / "soak.ledger.jsonl", spec, ticks)
    return report(data, samples, ops, a, ticks, wall, spec)


def launch(cmd, out: Path, period: float, samples: list):
    """Run the launch, sampling RSS into `samples` (and out/rss.json): (exit status, wall s)."""
    t0 = time.time()
    with open(out / "launch.log", "w") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, text=True)
        sampler = Sampler(proc.pid, period)
        sampler.start()
        rc = proc.wait()
        sampler.stop.set()
    samples += sampler.samples
    (out / "rss.json").write_text(json.dumps(samples))
    (out / "wall.json").write_text(json.dumps(time.time() - t0))
    if rc != 0:   # the launcher's own words (a bad option: one line naming it, exit 2)
        print((out / "launch.log").read_text()[-3000:], file=sys.stderr)
    return rc, time.time() - t0


def reps(ledger: Path, spec, ticks: int) -> tuple:
    """Per window {uav: rep at its end} (the prior, then each settlement's) and {uav: payments
    R_i summed to its end}, from the ledger L."""
    rep = {f"uav_{i}": float(u.rep_prior) for i, u in enumerate(spec.uavs)}
    paid = dict.fromkeys(rep, 0.0)
    entries = [json.loads(x) for x in ledger.read_text().splitlines() if x.strip()] if ledger.exists() else []
    out, pays, k = [], [], 0
    entries = [e for e in entries if "uav" in e and "rep" in e]
    for w in range(ticks // WINDOW):
        while k < len(entries) and entries[k]["time"] < (w + 1) * WINDOW:
            rep[entries[k]["uav"]] = float(entries[k]["rep"])
            paid[entries[k]["uav"]] = paid.get(entries[k]["uav"], 0.0) + float(entries[k].get("payment") or 0.0)
            k += 1
        out.append(dict(rep))
        pays.append(dict(paid))
    return out, pays


def _rss_at(samples, when_ns):
    i = bisect.bisect_right([s[0] for s in samples], when_ns) - 1
    return samples[max(i, 0)][1] if samples else {}


def report(data, samples, ops, a, ticks, wall, spec) -> int:
    from edge_orchestrator.core.incentives import gini
    from sim_world.core.operations import LOSS_CAUSES

    W, per_uav, losses = data["windows"], data["per_uav"], data["losses"]
    tick_log, tick_no = data["tick_log"], data["tick_no"]
    n_win = ticks // WINDOW
    arrivals = collections.Counter(int(x) // WINDOW for x in spec.extra["arrivals"])
    ids = [f"uav_{i}" for i in range(a.uavs)]
    print(f"soak: {a.uavs} UAVs, lambda {a.rate:g}, {ticks} ticks, seed {a.seed}: {wall:.0f} s")
    rows, log_at = [], dict(zip(tick_no, tick_log))
    for w in range(n_win):
        x = W[w]
        alive = x["alive"] or {}
        idle = [u for u in ids if alive.get(u) and not per_uav[w][u] and data["rep"][w][u] >= REP_THRESHOLD]
        end = log_at.get(min((w + 1) * WINDOW, max(tick_no)), tick_log[-1])
        rss = _rss_at(samples, end)
        ticks_w = max(x["ticks"], 1)
        topics = {k[6:]: v / ticks_w for k, v in x.items() if k.startswith("bytes:")}
        row = {"window": w, "arrived": arrivals[w], "dispatches": int(x["dispatches"]),
               "delivered": int(x["delivered"]), "missed": int(x["missed"]),
               "utilisation": round(x["held"] / (a.uavs * max(x["pool_views"], 1)), 3),
               "gini": round(gini([data["paid"][w][u] for u in ids]), 3), "live": int(x["live"]),
               "losses": dict(losses[w]), "idle_ungated": idle,
               "rss_mb": {k: round(v, 1) for k, v in rss.items()},
               "bytes_per_tick": round(sum(topics.values())), "tick_ms_median":
                   round(statistics.median(x["tick_times"]), 2) if x["tick_times"] else None,
               "top_topics": {k: round(v) for k, v in sorted(topics.items(), key=lambda kv: -kv[1])[:4]}}
        rows.append(row)
        print(json.dumps(row))
    first, second, last = rows[0], rows[1], rows[-1]
    rss1000 = _rss_at(samples, log_at.get(WINDOW, tick_log[0]))
    rss_end = _rss_at(samples, tick_log[-1])
    total_losses = collections.Counter()
    for c in losses.values():
        total_losses.update(c)
    saturation = last["delivered"] / max(last["arrived"], 1)
    if saturation < 0.9:
        print(f"saturated: the last window delivered {last['delivered']} of {last['arrived']} arrivals "
              f"({saturation:.2f}); the fleet serves about {a.rate * saturation:.2f} tasks per tick")
    print(json.dumps({
        "uavs": a.uavs, "rate": a.rate, "ticks": ticks, "seed": a.seed, "seeds": by_role(evaluation=[a.seed]),
        "wall_s": round(wall),
        "energy_losses": total_losses["energy"], "losses": {c: total_losses[c] for c in LOSS_CAUSES},
        "handbacks": ops.get("handbacks"),
        "dispatch_ratio_last_over_first": round(last["dispatches"] / max(first["dispatches"], 1), 3),
        "live_uavs_last_window": last["live"], "gini": ops["gini"], "deadline_miss": ops["deadline_miss_rate"],
        "delivered_per_1000_ticks": ops["delivered_per_1000_ticks"], "utilisation": ops["utilisation"],
        "rss_growth": {k: round(rss_end[k] / rss1000[k] - 1, 4) for k in rss_end if rss1000.get(k)},
        "bytes_per_tick_growth": round(last["bytes_per_tick"] / max(second["bytes_per_tick"], 1), 3),
        "tick_time_growth": round((last["tick_ms_median"] or 0) / (second["tick_ms_median"] or 1), 3),
        "saturation": round(saturation, 3)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())

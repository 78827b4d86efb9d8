"""CPU of each kind of process of a launch over a window of it, from /proc.

Runs the command given (a launch), samples the CPU time (user + system) of its every
descendant twice, at A and at B seconds after the start, and prints per kind of process
(world, orchestrator, planner, viz, agents) ms of CPU per wall second in that window and the
total; the launch's output goes to a file. Pick a window inside the idle episode of a launch
with a long one (system_ticks.write_scenarios(folder, N, idle_ticks)), then divide by the
ticks/s of that window (benchmarks/tick_phases.py on its recording) for CPU per tick.
Usage: python benchmarks/process_cpu.py A B [--log FILE] -- COMMAND ...
"""
from __future__ import annotations

import argparse
import collections
import os
import subprocess
import sys
import time

from stopping import popen, proc_stats, stop_on_signals, under

KINDS = ("world_node", "orchestrator", "viz", "uav_agent/lib/uav_agent/agents", "uav_agent/lib/uav_agent/agent",
         "planner_node/lib/planner_node/planner", "launcher")


def kind(cmdline: str) -> str:
    """The kind of a process by its executable (an agent's parameters name the planner too)."""
    exe = cmdline.split(" --ros-args")[0]
    for k in KINDS:
        if k in exe:
            return k.rsplit("/", 1)[-1]
    return "planner worker" if "multiprocessing" in cmdline else exe[:40]


def descendants(root: int) -> dict:
    """{pid: (CPU s, command line)} of root and everything below it."""
    tick = os.sysconf("SC_CLK_TCK")
    stats, out = proc_stats(), {}
    for pid in [root, *under(root, stats)]:
        try:
            with open(f"/proc/{pid}/cmdline") as f:
                cmd = f.read().replace("\0", " ")
        except OSError:   # gone meanwhile
            continue
        if pid in stats:
            out[pid] = ((int(stats[pid][11]) + int(stats[pid][12])) / tick, cmd)
    return out


def main() -> None:
    argv = sys.argv[1:]
    if "--" not in argv:
        raise SystemExit(__doc__)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", type=float)
    parser.add_argument("b", type=float)
    parser.add_argument("--log", default="process_cpu.log")
    args = parser.parse_args(argv[:argv.index("--")])
    if not 0 <= args.a < args.b:
        raise SystemExit("A and B: 0 <= A < B seconds")
    stop_on_signals()
    with open(args.log, "w") as log:
        proc = popen(argv[argv.index("--") + 1:], stdout=log, stderr=subprocess.STDOUT)
        t0, snaps = time.monotonic(), {}
        while proc.poll() is None and len(snaps) < 2:
            time.sleep(0.05)
            now = time.monotonic() - t0
            for name, at in (("a", args.a), ("b", args.b)):
                if name not in snaps and now >= at:
                    snaps[name] = (now, descendants(proc.pid))
        proc.wait()
    if len(snaps) < 2:
        raise SystemExit(f"the command ended before {args.b} s (its output: {args.log})")
    (ta, before), (tb, after) = snaps["a"], snaps["b"]
    rate, count = collections.Counter(), collections.Counter()
    for pid, (cpu, cmd) in after.items():
        if pid in before:
            rate[kind(cmd)] += (cpu - before[pid][0]) * 1e3 / (tb - ta)
            count[kind(cmd)] += 1
    for k, v in rate.most_common():
        print(f"{k:16s} x{count[k]:3d} {v:8.1f} ms CPU per s")
    print(f"total {sum(rate.values()):.1f} ms CPU per s over {tb - ta:.1f} s")


if __name__ == "__main__":
    main()

"""Where a fleet's tick goes: CPU per UAV-tick by kind of process, and by function, at each N.

For each N of --fleets, one launch of the whole system (signed, views on, agents in
containers as `--agents-per-process auto` puts them), its two episodes as fleet_scale's:
"idle" (the bare protocol) and "busy" (N tasks: the UAVs fly, plan and deliver). A thread
samples the CPU time (user + system, /proc) of every process of the launch every SAMPLE_S
(read between samples linearly);
the recording gives each WorldTick's wall time. The figure of a kind (world, orchestrator,
planner and its workers, viz, agents) is its CPU from the idle episode's third tick to the
busy episode's last, over the ticks in between and N: ms per UAV-tick, start-up left out.
Also the idle episode alone (idle_ms_per_uav_tick): the bare protocol, the same ticks
whatever the timing, while the busy episode's length moves with which routes come in time.
A linear system has the same figure at every N (issue 28: at N = 200 at most 1.3 x N = 20's).
--profile: each process also runs under cProfile (CPU time, uav_crowd_common.runtime), and
the top functions by own time of each kind are printed for the largest N.

    python benchmarks/fleet_breakdown.py [--fleets 20,50,100,200] [--baseline CHECKOUT] [--results FILE]
--baseline: an A/B in one run. At each N the baseline checkout (built: its install/, its
tools/env.sh) is launched first, then this one, so both see the machine's load alike; the
JSON adds the baseline's figures and busy_ticks_per_s_over_baseline per N.
"""
from __future__ import annotations

import argparse
import bisect
import collections
import json
import os
import pstats
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import results_out  # noqa: E402
from uav_crowd_common.manifest import commit as manifest_commit  # noqa: E402
from uav_crowd_common.seeds import by_role  # noqa: E402
import system_ticks  # noqa: E402  (loopback discovery, a domain of its own)
from process_cpu import descendants, kind  # noqa: E402

SAMPLE_S = 0.1
IDLE_TICKS, BUSY_TICKS = 60, 40   # fleet_scale's episodes, longer: a window of seconds at N = 20


def kind_of(cmd: str) -> str:
    k = kind(cmd)
    return {"world_node": "world", "agent": "agents", "planner worker": "planner"}.get(k, k)


class CpuSampler(threading.Thread):
    """[(epoch s, {kind: CPU s so far})] of a launch: each process's latest reading is kept,
    so a process that has exited still counts with what it used."""

    def __init__(self, root: int):
        super().__init__(daemon=True)
        self.root, self.series, self.stop = root, [], threading.Event()
        self._last: dict = {}   # pid -> (CPU s, kind)

    def run(self) -> None:
        while not self.stop.wait(SAMPLE_S):
            for pid, (cpu, cmd) in descendants(self.root).items():
                self._last[pid] = (cpu, kind_of(cmd))
            per = collections.Counter()
            for cpu, k in self._last.values():
                per[k] += cpu
            self.series.append((time.time(), dict(per)))

    def at(self, when: float) -> dict:
        """{kind: CPU s} at `when`, between the samples either side of it (linear)."""
        times = [s[0] for s in self.series]
        i = bisect.bisect_right(times, when)
        if i == 0 or i == len(times):
            return self.series[min(i, len(times) - 1)][1] if self.series else {}
        (t0, a), (t1, b) = self.series[i - 1], self.series[i]
        w = (when - t0) / max(t1 - t0, 1e-9)
        return {k: a.get(k, 0.0) + w * (b.get(k, 0.0) - a.get(k, 0.0)) for k in set(a) | set(b)}


def checkout_env(folder: Path) -> dict:
    """The environment `source FOLDER/tools/env.sh` gives (that checkout's install/ and venv)."""
    bare = {k: os.environ[k] for k in ("PATH", "HOME") if k in os.environ}
    out = subprocess.run(["bash", "-c", f"cd {folder} && source tools/env.sh >/dev/null && env -0"],
                         capture_output=True, check=True, env=bare).stdout
    env = dict(kv.split("=", 1) for kv in out.decode().split("\0") if "=" in kv)
    for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE"):
        env[k] = os.environ[k]
    return env


def launch(n: int, tmp: Path, profile_dir, env=None, cwd=None, per_process=None) -> dict:
    scen = system_ticks.write_scenarios(tmp / f"fleet_{n}", n, IDLE_TICKS, busy_tasks=n, busy_ticks=BUSY_TICKS)
    bag = tmp / f"fleet_{n}.mcap"
    env = dict(env or os.environ)
    cmd = [env.get("VIRTUAL_ENV", sys.prefix) + "/bin/python", "-m", "uav_crowd_bringup.launcher", "--uavs", str(n), "--episodes", "2",
           "--seed", str(system_ticks.SEED), "--scenario", str(scen), "--record", str(bag),
           "--domain-id", os.environ["ROS_DOMAIN_ID"], "--stop-timeout", "20",
           "--param", "world:discovery_timeout_s=150.0"]
    if per_process:
        cmd += ["--agents-per-process", str(per_process)]
    if profile_dir:
        env["UAV_CROWD_PROFILE_DIR"] = str(profile_dir)
    with open(tmp / f"fleet_{n}.log", "w") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, cwd=cwd)
        sampler = CpuSampler(proc.pid)
        sampler.start()
        try:
            rc = proc.wait(timeout=900)
        except subprocess.TimeoutExpired:
            proc.terminate()
            rc = proc.wait()
        sampler.stop.set()
        sampler.join()
    eps = system_ticks.tick_times(str(bag)) if bag.exists() else {}
    idle, busy = eps.get(0, []), eps.get(1, [])
    if rc != 0 or len(idle) < 4 or len(busy) < 2:
        return {"error": f"exit {rc}, {len(idle)} idle and {len(busy)} busy ticks (log {tmp / f'fleet_{n}.log'})"}
    t_a, t_b = idle[system_ticks.WARMUP_INTERVALS], busy[-1]
    busy_gaps = system_ticks.tick_gaps(busy)
    ticks = len(idle) - system_ticks.WARMUP_INTERVALS - 1 + len(busy)
    a, b = sampler.at(t_a), sampler.at(t_b)
    per_kind = {k: (b.get(k, 0.0) - a.get(k, 0.0)) * 1e3 / (ticks * n) for k in sorted(set(a) | set(b))}
    # the idle episode alone: the bare protocol, the same ticks whatever the timing (the busy
    # episode's length moves with which routes come in time: planner fallbacks)
    i_b = sampler.at(idle[-1])
    idle_ticks = len(idle) - system_ticks.WARMUP_INTERVALS - 1
    idle_ms = sum(i_b.get(k, 0.0) - a.get(k, 0.0) for k in i_b if k != "launcher") * 1e3 / max(idle_ticks * n, 1)
    return {"ticks": ticks, "wall_s": round(t_b - t_a, 1),
            "busy_ticks_per_s": round(len(busy_gaps) / sum(busy_gaps), 2) if busy_gaps else None, "ms_per_uav_tick": {k: round(v, 3) for k, v in per_kind.items()},
            "total_ms_per_uav_tick": round(sum(v for k, v in per_kind.items() if k != "launcher"), 3),
            "idle_ms_per_uav_tick": round(idle_ms, 3), "agents_idle_ms_per_uav_tick":
                round((i_b.get("agents", 0.0) - a.get("agents", 0.0)) * 1e3 / max(idle_ticks * n, 1), 3)}


def top_functions(profile_dir: Path, k: int = 8) -> dict:
    """{process: [(function, own CPU s)]} of each .prof, the k costliest by own time."""
    out = {}
    for prof in sorted(profile_dir.glob("*.prof")):
        st = pstats.Stats(str(prof))
        rows = sorted(st.stats.items(), key=lambda kv: -kv[1][2])[:k]   # (cc, nc, tottime, cumtime, callers)
        out[prof.stem] = [(f"{Path(f).name}:{line} {fn}", round(v[2], 2)) for (f, line, fn), v in rows]
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--fleets", default="20,50,100,200", help="comma-separated N")
    p.add_argument("--label", default="this checkout")
    p.add_argument("--baseline", metavar="CHECKOUT", default=None,
                   help="a built checkout to launch in turn with this one at each N (an A/B in one run)")
    p.add_argument("--agents-per-process", type=int, default=None, metavar="K",
                   help="agents per container process (default: the launcher's auto, N / 10)")
    p.add_argument("--profile", action="store_true", help="cProfile every process; top functions of the largest N")
    p.add_argument("--results", metavar="FILE", default=None, help="also write the output into FILE with its manifest entry")
    a = p.parse_args(argv)
    try:
        fleets = [int(x) for x in a.fleets.split(",") if x.strip()]
    except ValueError:
        print(f"error: --fleets: comma-separated integers, got {a.fleets!r}", file=sys.stderr)
        return 2
    if not fleets or min(fleets) < 1:
        print(f"error: --fleets: at least one fleet of at least 1 UAV, got {a.fleets!r}", file=sys.stderr)
        return 2
    return results_out.run(a.results, lambda: _breakdown(a, fleets), argv)


def _breakdown(a, fleets) -> int:
    system_ticks.stopping.stop_on_signals()
    tmp = Path(tempfile.mkdtemp(prefix="fleet_breakdown_"))
    root = Path(__file__).resolve().parents[1]
    sides = [(a.label, checkout_env(root), root)]
    if a.baseline:
        base = Path(a.baseline).resolve()
        if not (base / "install" / "setup.bash").exists():
            print(f"error: --baseline: {base} is not a built checkout (no install/setup.bash)", file=sys.stderr)
            return 2
        sides.insert(0, (f"baseline {manifest_commit(base, base)[:7]}", checkout_env(base), base))
    rows, prof, other = {}, None, {}
    for n in fleets:
        for label, env, cwd in sides:   # in turn at each N: the machine's load shared alike
            prof = tmp / f"prof_{n}" if a.profile and label == a.label else None
            t0 = time.time()
            r = launch(n, tmp / label.replace(" ", "_"), prof, env, cwd, a.agents_per_process)
            (rows if label == a.label else other)[n] = r
            print(f"[{label}] N={n}: {json.dumps(r)} ({time.time() - t0:.0f} s)", flush=True)
    if a.profile and prof is not None and prof.exists():
        for name, funcs in top_functions(prof).items():
            print(f"[{a.label}] N={fleets[-1]} {name}: " + "; ".join(f"{f} {s} s" for f, s in funcs), flush=True)
    ok = {n: r for n, r in rows.items() if "error" not in r}
    small, large = min(fleets), max(fleets)
    ratio = (round(ok[large]["total_ms_per_uav_tick"] / ok[small]["total_ms_per_uav_tick"], 2)
             if small in ok and large in ok and small != large else None)
    out = {"label": a.label, "cpu_ms_per_uav_tick": {str(n): r["total_ms_per_uav_tick"] for n, r in ok.items()},
           "by_kind": {str(n): r["ms_per_uav_tick"] for n, r in ok.items()},
           "busy_ticks_per_s": {str(n): r["busy_ticks_per_s"] for n, r in ok.items()},
           "idle_ms_per_uav_tick": {str(n): r["idle_ms_per_uav_tick"] for n, r in ok.items()},
           f"ratio_n{large}_over_n{small}": ratio, "target_ratio": 1.3,
           "agents_per_process": a.agents_per_process or "auto", "seeds": by_role(evaluation=[system_ticks.SEED]),
           "errors": {str(n): r["error"] for n, r in rows.items() if "error" in r}}
    if other:
        good = {n: r for n, r in other.items() if "error" not in r}
        out["baseline"] = {"label": sides[0][0],
                           "cpu_ms_per_uav_tick": {str(n): r["total_ms_per_uav_tick"] for n, r in good.items()},
                           "busy_ticks_per_s": {str(n): r["busy_ticks_per_s"] for n, r in good.items()},
                           "idle_ms_per_uav_tick": {str(n): r["idle_ms_per_uav_tick"] for n, r in good.items()}}
        out["busy_ticks_per_s_over_baseline"] = {
            str(n): round(ok[n]["busy_ticks_per_s"] / good[n]["busy_ticks_per_s"], 2)
            for n in ok if n in good and ok[n]["busy_ticks_per_s"] and good[n]["busy_ticks_per_s"]}
    print(json.dumps(out))
    return 0 if len(ok) == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())

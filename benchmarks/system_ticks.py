"""Lockstep ticks per second of the multi-node system, beside the DDS ping-pong round trip.

For N = 3, 10, 50 UAV agents (--quick: 3, 10), once with every node its own process and once
with all nodes in one process (`--in-process`), one launch of the whole system
(uav_crowd_bringup.launcher) runs two episodes of a scenario folder:
  episode 0 "idle": one task that no UAV has the energy to reach (energy_budget 0.5: the
      dispatch heuristic's energy feasibility is 0) and a deadline past t_max, so nobody is
      ever assigned and every UAV holds still until t_max: every tick is the bare
      protocol (WorldTick -> N signed statuses -> AssignmentArray -> N actions), t_max + 1
      ticks of steady state. This is the figure `ticks_per_s` reports.
  episode 1 "busy": 3N paper-default tasks; the UAVs fly (planner routes, PPO policy, BFS
      distance fields, outcomes) until every task is terminal (often only 15-40 ticks);
      not run for N = 50 (its 150 tasks would take minutes).
Ticks are timed from the recording: the DDS source timestamps of /world/tick per episode;
the first 2 intervals of each episode (registration, first plans) are left out as start-up.
Ping-pong: this process and a child process on the same domain bounce an std_msgs/Int64 on
loopback (reliable, keep-last 10), rclpy on both sides, p50/p99 round trip.
Fan-out (N <= 10): one Int64 out to N rclpy echo processes and all N answers back
(benchmarks/dds_fanout.py); a tick holds two of these, so it is the floor for N agents.
Recorder: McapBagWriter messages/s for 52-byte CDR messages (benchmarks/recorder_rate.py),
and end to end: the child bursts 52-byte std_msgs/String messages over DDS into a GraphRecorder
here (recorder_kept_of_burst of dds_published; recorder_lost_reported: the sequence numbers the
recorder itself saw missing). Not a plain type such as Int64, as none of the system's per-tick
messages is: Fast DDS hands a plain type by data-sharing from the writer's own keep-last history,
which a reader that falls behind loses, whatever its depth.
Views (the viz node, on in every launch above): viz_overhead_ratio_n10 = the median busy tick
of N = 10 processes with the viz node ÷ without it (--no-viz), launches taken in turn off/on
in the same run (target <= 1.2); `--viz-overhead` runs only that part, with --viz-repeats pairs.
Security: security_overhead_ratio_n10 = the median busy tick of N = 10 processes with every
message sealed and checked (a throwaway keystore, the default) ÷ without (the launcher's
benchmark-only --unsigned-for-benchmark), launches in turn off/on, views off (target <= 1.15);
`--security-overhead` runs only that part, with --viz-repeats pairs.
Above 10 UAVs the launcher's `--agents-per-process auto` puts the agents in containers
(N = 50: 5 processes of 10 agents). Every process: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, ROS_DOMAIN_ID (default 101 + pid % 100).
Fleets (--fleets, default 100,200): agents in containers, benchmarks/fleet_scale.py; with
busy_tick_over_floor_n10 = the busy tick at N = 10 in processes / twice the 10-way fan-out.
Usage: python benchmarks/system_ticks.py [--quick] [--uavs 3,10,50] [--modes processes,in_process]
       [--fleets 100,200]
       python benchmarks/system_ticks.py --uavs '' --fleets 100,200     # the fleets only
       python benchmarks/system_ticks.py --viz-overhead [--viz-repeats 2]
       python benchmarks/system_ticks.py --security-overhead [--viz-repeats 2]
       ... --out docs/results/system_ticks.txt   # also into FILE, with its MANIFEST.json entry
The launches fly evaluation seed EVAL_SEED (uav_crowd_common.seeds); each JSON line names it.
Last line: one JSON object.
"""
from __future__ import annotations

import argparse
import io
import json
import os
import pathlib
import statistics
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
for _pkg in ("sim_world", "uav_crowd_common", "uav_crowd_bringup", "edge_orchestrator"):
    sys.path.insert(0, str(ROOT / "src" / _pkg))
sys.path.insert(0, str(ROOT / "benchmarks"))
import stopping  # noqa: E402

from results_out import add_out, run  # noqa: E402
from uav_crowd_common.seeds import EVAL_SEED as SEED, by_role  # noqa: E402

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(101 + os.getpid() % 100))

PING, PONG, BURST = "/bench/ping", "/bench/pong", "/bench/burst"
BURST_CHARS = 43   # CDR: 4 header + 4 length + 43 + 1 = 52 bytes, as recorder_rate.py's messages
WARMUP_INTERVALS = 2


def _qos():
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


# ------------------------------------------------------------------ ping-pong partner (child)
def pong_main() -> None:
    """Echo /bench/ping on /bench/pong; a negative ping -M: publish M messages on /bench/burst."""
    import rclpy
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Int64, String

    rclpy.init()   # its handlers: SIGTERM from the parent shuts it down, and the loop ends
    node = rclpy.create_node("bench_pong")
    pub = node.create_publisher(Int64, PONG, _qos())
    burst = node.create_publisher(String, BURST, QoSProfile(
        depth=1000, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE))
    state = {"burst": 0}

    def on_ping(msg):
        if msg.data < 0:
            state["burst"] = -msg.data
        else:
            pub.publish(msg)
    node.create_subscription(Int64, PING, on_ping, _qos())
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.1)
            if state["burst"]:
                out = String(data="b" * BURST_CHARS)
                for _ in range(state["burst"]):
                    burst.publish(out)
                state["burst"] = 0
                pub.publish(Int64(data=-1))   # burst sent
    except Exception:  # noqa: BLE001 - shutdown by SIGTERM/SIGINT
        pass
    finally:
        rclpy.try_shutdown()


def pingpong_and_recorder(n_trips: int, n_burst: int) -> dict:
    """Round trips to the child process, then the recorder's rate for a DDS burst from it."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import Int64

    from sim_world.recording.recorder import GraphRecorder
    from sim_world.recording.writer import McapBagWriter

    child = stopping.popen([sys.executable, __file__, "--pong"], env=dict(os.environ))
    stopping.ros_init()
    node = rclpy.create_node("bench_ping")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    got = []
    pub = node.create_publisher(Int64, PING, _qos())
    node.create_subscription(Int64, PONG, lambda m: got.append(m.data), _qos())
    try:
        deadline = time.monotonic() + 30
        while (pub.get_subscription_count() == 0 or node.count_publishers(PONG) == 0) \
                and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        # matched both ways: a few echoes first (discovery completes on the reader side too)
        while not got and time.monotonic() < deadline:
            pub.publish(Int64(data=0))
            ex.spin_once(timeout_sec=0.1)
        rtts = []
        for i in range(1, n_trips + 1):
            got.clear()
            t0 = time.perf_counter()
            pub.publish(Int64(data=i))
            while i not in got:
                ex.spin_once(timeout_sec=1.0)
                if time.perf_counter() - t0 > 2.0:
                    break
            rtts.append((time.perf_counter() - t0) * 1e3)
        rtts.sort()
        out = {"pingpong_rtt_ms": statistics.median(rtts),
               "pingpong_p99_ms": rtts[min(len(rtts) - 1, int(0.99 * len(rtts)))],
               "pingpong_trips": len(rtts)}
        # recorder end to end: burst over DDS -> GraphRecorder -> McapBagWriter (memory)
        writer = McapBagWriter(io.BytesIO())
        rec = GraphRecorder(node, writer, topics=[BURST])
        deadline = time.monotonic() + 10
        while BURST not in rec._subs and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
            rec.discover()
        t_wait = time.monotonic() + 1.0   # let the new reader match the child's writer
        while time.monotonic() < t_wait:
            ex.spin_once(timeout_sec=0.05)
        got.clear()
        pub.publish(Int64(data=-n_burst))
        t0 = time.perf_counter()
        last, last_n = t0, 0
        while time.perf_counter() - last < 1.0 and time.perf_counter() - t0 < 30:
            ex.spin_once(timeout_sec=0.1)
            n = rec.stats().get(BURST, {}).get("received", 0)
            if n != last_n:
                last, last_n = time.perf_counter(), n
            if n >= n_burst:
                break
        received = rec.stats().get(BURST, {}).get("received", 0)
        out["recorder_dds"] = {"published": n_burst, "recorded": received,
                               "lost_reported": rec.loss().get(BURST, 0),
                               "messages_per_s": received / max(last - t0, 1e-9)}
        rec.stop()
        writer.close()
    finally:
        stopping.stop(child)
        node.destroy_node()
        rclpy.try_shutdown()
    return out


# ------------------------------------------------------------------ the system runs
def write_scenarios(folder: pathlib.Path, n: int, idle_ticks: int, busy_tasks: int = 0,
                    busy_ticks: int = 0) -> pathlib.Path:
    """busy_tasks: 3N unless given; busy_ticks: the busy episode's t_max (0: the default)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "0_idle.yaml").write_text(
        f"kind: scenario\nname: bench_idle\nn_uavs: {n}\nn_tasks: 1\nt_max: {idle_ticks}\n"
        "energy_budget: 0.5\ntasks: {deadline: [100000, 100000]}\n")
    (folder / "1_busy.yaml").write_text(
        f"kind: scenario\nname: bench_busy\nn_uavs: {n}\nn_tasks: {busy_tasks or 3 * n}\n"
        + (f"t_max: {busy_ticks}\n" if busy_ticks else ""))
    return folder


def tick_times(bag: str) -> dict:
    """episode -> source timestamps (s) of its /world/tick messages, in tick order."""
    from rclpy.serialization import deserialize_message
    from uav_crowd_msgs.msg import WorldTick

    from sim_world.recording.bagio import iter_raw_messages

    out: dict = {}
    for m in iter_raw_messages(bag, ["/world/tick"]):
        msg = deserialize_message(m.data, WorldTick)
        out.setdefault(int(msg.episode), []).append((int(msg.tick), m.publish_time / 1e9))
    return {k: [t for _, t in sorted(v)] for k, v in out.items()}


def tick_gaps(times: list) -> list:
    return [b - a for a, b in zip(times, times[1:])][WARMUP_INTERVALS:]


def tick_figures(times: list) -> dict:
    gaps = tick_gaps(times)
    if not gaps:
        return {"ticks": len(times), "ticks_per_s": None}
    gaps.sort()
    return {"ticks": len(gaps), "ticks_per_s": len(gaps) / sum(gaps),
            "median_ms": statistics.median(gaps) * 1e3,
            "p95_ms": gaps[min(len(gaps) - 1, int(0.95 * len(gaps)))] * 1e3}


def run_system(mode: str, n: int, idle_ticks: int, tmp: pathlib.Path, timeout_s: float,
               busy: bool = True, viz: bool = True, tag: str = "", signed: bool = True,
               scenarios=None) -> dict:
    """One launch; start_s: launch to the first WorldTick; cpu_s: CPU of every process of it."""
    scen = scenarios or write_scenarios(tmp / f"scen_{n}", n, idle_ticks)
    bag = tmp / f"{mode}_{n}{tag}.mcap"
    cmd = [sys.executable, "-m", "uav_crowd_bringup.launcher", "--uavs", str(n), "--episodes", "2" if busy else "1",
           "--seed", str(SEED), "--scenario", str(scen), "--record", str(bag),
           "--domain-id", os.environ["ROS_DOMAIN_ID"], "--stop-timeout", "20",
           # start-up on a loaded 2-core machine: 50 agents importing torch take a while
           "--param", "world:discovery_timeout_s=150.0"]
    if mode == "in_process":
        cmd.append("--in-process")
    if not viz:
        cmd.append("--no-viz")
    if not signed:   # the only user of this switch: security_overhead below
        cmd.append("--unsigned-for-benchmark")
    t0, epoch0, cpu0 = time.perf_counter(), time.time(), _children_cpu_s()
    run = stopping.run(cmd, capture_output=True, text=True, timeout=timeout_s, cwd=ROOT)
    wall, cpu = time.perf_counter() - t0, _children_cpu_s() - cpu0
    said = [ln for ln in run.stdout.splitlines() if "answers lost" in ln or "applied without" in ln]
    lost = len(said)
    for line in said[:5]:   # what was lost, and where: the figure alone would not say
        print(f"  LOSS ({mode} N={n}{tag}): {line}", file=sys.stderr, flush=True)
    if run.returncode != 0 and not bag.exists():
        why = [ln for ln in run.stdout.splitlines() if "error" in ln.lower() or "crashed" in ln]
        print("\n".join(why[:10]) or run.stdout[-3000:], run.stderr[-2000:], file=sys.stderr)
        return {"error": f"exit {run.returncode}", "wall_s": wall}
    eps = tick_times(str(bag))
    if run.returncode != 0 and not eps:
        return {"error": f"exit {run.returncode}", "wall_s": wall}
    return {"idle": tick_figures(eps.get(0, [])), "busy": tick_figures(eps.get(1, [])),
            "busy_gaps": tick_gaps(eps.get(1, [])),
            "start_s": min(t[0] for t in eps.values()) - epoch0 if eps else None,
            "cpu_s": cpu, "ticks_all": sum(len(t) for t in eps.values()),
            "wall_s": wall, "loss_lines": lost, "exit": run.returncode}


def _children_cpu_s() -> float:
    import resource

    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def viz_overhead(n: int, idle_ticks: int, tmp: pathlib.Path, repeats: int, on_runs=()) -> dict:
    """Median busy tick with the viz node ÷ without, N agents as processes; launches in turn
    off, on (`on_runs`: launches with it already made in this run, counted in)."""
    gaps = {True: [g for r in on_runs for g in r.get("busy_gaps", [])], False: []}
    for k in range(repeats):
        for viz in (False, True):
            r = run_system("processes", n, idle_ticks, tmp, timeout_s=240, viz=viz, tag=f"_viz{int(viz)}_{k}")
            gaps[viz] += r.get("busy_gaps", [])
            print(f"  viz {'on ' if viz else 'off'} #{k}: busy median "
                  f"{statistics.median(r['busy_gaps']) * 1e3 if r.get('busy_gaps') else float('nan'):.1f} ms "
                  f"({len(r.get('busy_gaps', []))} ticks)", flush=True)
    if not gaps[True] or not gaps[False]:
        return {"ratio": None}
    on, off = statistics.median(gaps[True]) * 1e3, statistics.median(gaps[False]) * 1e3
    return {"ratio": on / off, "on_ms": on, "off_ms": off, "ticks": {"on": len(gaps[True]), "off": len(gaps[False])}}


def security_overhead(n: int, idle_ticks: int, tmp: pathlib.Path, repeats: int) -> dict:
    """Median busy tick with seals made and checked ÷ without (no keystore), N agents as
    processes, launches in turn off, on, views off in both."""
    gaps = {True: [], False: []}
    for k in range(repeats):
        for signed in (False, True):
            r = run_system("processes", n, idle_ticks, tmp, timeout_s=240, viz=False, signed=signed,
                           tag=f"_sec{int(signed)}_{k}")
            gaps[signed] += r.get("busy_gaps", [])
    if not gaps[True] or not gaps[False]:
        return {"ratio": None}
    on, off = statistics.median(gaps[True]) * 1e3, statistics.median(gaps[False]) * 1e3
    print(f"N={n} processes: busy tick median signed {on:.1f} ms, unsigned {off:.1f} ms: security "
          f"overhead ratio {on / off:.3f} (target <= 1.15): {'met' if on / off <= 1.15 else 'NOT met'} "
          f"[{len(gaps[True])} / {len(gaps[False])} ticks]", flush=True)
    return {"ratio": on / off, "on_ms": on, "off_ms": off}


def print_viz(v: dict, n: int) -> None:
    if v["ratio"] is not None:
        print(f"N={n} processes: busy tick median with views {v['on_ms']:.1f} ms, without {v['off_ms']:.1f} ms: "
              f"viz overhead ratio {v['ratio']:.3f} (target <= 1.2): {'met' if v['ratio'] <= 1.2 else 'NOT met'} "
              f"[{v['ticks']['on']} / {v['ticks']['off']} ticks]", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pong", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--quick", action="store_true", help="N = 3, 10 and fewer ticks")
    parser.add_argument("--uavs", default=None, help="comma-separated N (default 3,10,50; '' none)")
    parser.add_argument("--modes", default="processes,in_process")
    parser.add_argument("--trips", type=int, default=None, help="ping-pong round trips")
    parser.add_argument("--fleets", default=None, help="comma-separated fleets in agent containers "
                        "(benchmarks/fleet_scale.py; default 100,200, none with --quick; '' none)")
    parser.add_argument("--viz-overhead", action="store_true", help="only the viz node's cost (N = 10)")
    parser.add_argument("--viz-repeats", type=int, default=2, help="off/on launch pairs for --viz-overhead")
    parser.add_argument("--security-overhead", action="store_true",
                        help="only the cost of signing and checking (N = 10), --viz-repeats pairs")
    add_out(parser)
    args = parser.parse_args()
    if args.pong:
        return pong_main()
    stopping.stop_on_signals()
    return run(args.out, lambda: _main(args))


def _main(args) -> None:
    seeds = by_role(evaluation=[SEED])
    if args.viz_overhead:
        with tempfile.TemporaryDirectory(prefix="system_ticks_") as tmpdir:
            v = viz_overhead(10, 60, pathlib.Path(tmpdir), args.viz_repeats)
        print_viz(v, 10)
        print(json.dumps({"viz_overhead_ratio_n10": None if v["ratio"] is None else round(v["ratio"], 3),
                          "viz_busy_tick_median_ms": {k: round(v[k], 2) for k in ("on_ms", "off_ms") if k in v},
                          "seeds": seeds}))
        return
    if args.security_overhead:
        with tempfile.TemporaryDirectory(prefix="system_ticks_") as tmpdir:
            s = security_overhead(10, 60, pathlib.Path(tmpdir), args.viz_repeats)
        print(json.dumps({"security_overhead_ratio_n10": None if s["ratio"] is None else round(s["ratio"], 3),
                          "seeds": seeds}))
        return
    uavs = args.uavs if args.uavs is not None else ("3,10" if args.quick else "3,10,50")
    ns = [int(x) for x in uavs.split(",") if x]   # --uavs '': the fleets only
    modes = args.modes.split(",")
    from fleet_scale import FLEETS, fleet_figures, run_fleets

    fleet_ns = [int(x) for x in (args.fleets if args.fleets is not None else
                                 ("" if args.quick else ",".join(map(str, FLEETS)))).split(",") if x]
    trips = args.trips or (300 if args.quick else 1000)
    print(f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}, loopback discovery; N = {ns}, modes {modes}",
          flush=True)

    from dds_fanout import fanout_rtt
    from recorder_rate import bag_writer_rate

    mid = pingpong_and_recorder(trips, 5000 if args.quick else 20000)
    rtt = mid["pingpong_rtt_ms"]
    print(f"DDS ping-pong (2 processes, reliable, depth 10): p50 {rtt:.3f} ms, "
          f"p99 {mid['pingpong_p99_ms']:.3f} ms over {mid['pingpong_trips']} round trips", flush=True)
    fanout = {n: fanout_rtt(n, trips) for n in ns if n <= 10}
    for n, f in fanout.items():
        print(f"DDS fan-out/fan-in to {n} echo processes: p50 {f['p50_ms']:.3f} ms, "
              f"p99 {f['p99_ms']:.3f} ms over {f['trips']} round trips", flush=True)
    rec_zstd = bag_writer_rate(50_000 if args.quick else 200_000, "zstd", io.BytesIO())
    dds = mid["recorder_dds"]
    print(f"recorder: McapBagWriter (zstd, memory) {rec_zstd:,.0f} msg/s; over DDS "
          f"{dds['messages_per_s']:,.0f} msg/s ({dds['recorded']}/{dds['published']} recorded, "
          f"{dds['lost_reported']} reported lost)",
          flush=True)

    results: dict = {}
    with tempfile.TemporaryDirectory(prefix="system_ticks_") as tmpdir:
        tmp = pathlib.Path(tmpdir)
        for n in ns:
            idle_ticks = (60 if args.quick else 150) if n < 50 else 40
            for mode in modes:
                # N = 50: the idle episode only (150 tasks flown would take minutes)
                r = run_system(mode, n, idle_ticks, tmp, timeout_s=240, busy=n < 50)
                results[f"{mode}/{n}"] = r
                if "error" in r:
                    print(f"{mode:>10} N={n:>2}: {r['error']} after {r['wall_s']:.0f} s", flush=True)
                    continue
                line = f"{mode:>10} N={n:>2}:"
                for wl in ("idle", "busy"):
                    f = r[wl]
                    if f.get("ticks_per_s"):
                        line += (f"  {wl} {f['ticks_per_s']:6.1f} ticks/s (median {f['median_ms']:.1f} ms,"
                                 f" p95 {f['p95_ms']:.1f} ms, {f['ticks']} ticks)")
                print(line + f"  [launch {r['wall_s']:.0f} s{', LOSS' if r['loss_lines'] else ''}]", flush=True)
        fleets = run_fleets(run_system, write_scenarios, fleet_ns, tmp)
        viz = {"ratio": None}
        if 10 in ns and "processes" in modes and "error" not in results["processes/10"]:
            viz = viz_overhead(10, 60 if args.quick else 150, tmp, 1, on_runs=[results["processes/10"]])
            print_viz(viz, 10)
        sec = {"ratio": None}
        if 10 in ns and "processes" in modes and "error" not in results["processes/10"]:
            sec = security_overhead(10, 60 if args.quick else 150, tmp, 1)

    def fig(wl: str, key: str) -> dict:
        out: dict = {}
        for name, r in results.items():
            mode, n = name.split("/")
            v = r.get(wl, {}).get(key) if "error" not in r else None
            out.setdefault(mode, {})[n] = None if v is None else round(v, 2)
        return out

    tps = fig("idle", "ticks_per_s")
    med = fig("idle", "median_ms")
    n10 = med.get("processes", {}).get("10")
    ratio = None if n10 is None else n10 / rtt
    fan10 = fanout.get(10, {}).get("p50_ms")
    over_fan = None if n10 is None or not fan10 else n10 / fan10
    if ratio is not None:
        print(f"N=10 processes: one tick (median) = {ratio:.2f} x the ping-pong round trip "
              f"(goal <= 4): {'met' if ratio <= 4 else 'NOT met'}", flush=True)
    if over_fan is not None:
        print(f"N=10 processes: one tick (median) = {over_fan:.2f} x the 10-way fan-out/fan-in round "
              f"trip ({fan10:.3f} ms = {fan10 / rtt:.1f} x the ping-pong; a tick holds two)", flush=True)
    print(json.dumps({
        "ticks_per_s": tps, "tick_median_ms": med, "tick_p95_ms": fig("idle", "p95_ms"),
        "busy_ticks_per_s": fig("busy", "ticks_per_s"), "busy_tick_median_ms": fig("busy", "median_ms"),
        "pingpong_rtt_ms": round(rtt, 4), "pingpong_p99_ms": round(mid["pingpong_p99_ms"], 4),
        "tick_over_rtt_n10_processes": None if ratio is None else round(ratio, 2),
        "fanout_rtt_ms": {str(n): round(f["p50_ms"], 4) for n, f in fanout.items() if f["p50_ms"]},
        "tick_over_fanout_n10_processes": None if over_fan is None else round(over_fan, 2),
        "recorder_messages_per_s": {"mcap_writer_zstd_memory": round(rec_zstd),
                                    "dds_end_to_end": round(dds["messages_per_s"]),
                                    "dds_recorded": dds["recorded"], "dds_published": dds["published"]},
        "recorder_kept_of_burst": dds["recorded"], "recorder_lost_reported": dds["lost_reported"],
        "loss_lines": {k: r.get("loss_lines") for k, r in results.items()},
        # CPU of every process of the launch / its ticks, start-up included (an upper bound)
        "cpu_ms_per_tick": {k: round(r["cpu_s"] / max(r["ticks_all"], 1) * 1e3) for k, r in results.items()
                            if "cpu_s" in r},
        "viz_overhead_ratio_n10": None if viz["ratio"] is None else round(viz["ratio"], 3),
        "security_overhead_ratio_n10": None if sec["ratio"] is None else round(sec["ratio"], 3),
        **fleet_figures(fleets, fig("busy", "median_ms").get("processes", {}).get("10"), fan10),
        "seeds": seeds,
    }))


if __name__ == "__main__":
    sys.exit(main())

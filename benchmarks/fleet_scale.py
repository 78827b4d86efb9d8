"""Fleets of 100-200 UAVs for benchmarks/system_ticks.py (its `--fleets`, default 100,200).

Each fleet is one launch with every node in its own process except the agents, which the
launcher puts in containers (`--agents-per-process auto`: about 10 processes, however large
the fleet). Two episodes: "idle" (IDLE_TICKS ticks of the bare protocol, as system_ticks'
idle) and "busy" (N paper-default tasks, t_max BUSY_TICKS: the UAVs fly, plan and deliver;
3N tasks and the default t_max would take minutes at N = 200). Figures: start_s (launch to the
first WorldTick), busy ticks/s (the first 2 intervals left out, as system_ticks does), CPU
seconds of every process of the launch per tick (start-up included, so an upper bound).
busy_tick_over_floor_n10: system_ticks' busy tick at N = 10 in processes over twice the
10-way fan-out/fan-in of the same run (a tick holds two; target <= 2.0).
"""
from __future__ import annotations

import pathlib

from uav_crowd_bringup.containers import agents_per_process

FLEETS = (100, 200)
IDLE_TICKS, BUSY_TICKS = 20, 30
TARGETS = {"start_s_n100": ("<=", 20.0), "busy_ticks_per_s_n100": (">=", 5.0),
           "busy_ticks_per_s_n200": (">=", 2.0), "busy_tick_over_floor_n10": ("<=", 2.0)}


def run_fleets(run_system, write_scenarios, ns, tmp: pathlib.Path) -> dict:
    """N -> run_system's result for each fleet, with `processes` (agent containers + 4)."""
    out = {}
    for n in ns:
        scen = write_scenarios(tmp / f"fleet_{n}", n, IDLE_TICKS, busy_tasks=n, busy_ticks=BUSY_TICKS)
        r = run_system("processes", n, IDLE_TICKS, tmp, timeout_s=600, scenarios=scen, tag="_fleet")
        k = agents_per_process(n, None)
        r["processes"] = -(-n // k) + 4   # world, viz, orchestrator, planner
        r["agents_per_process"] = k
        out[n] = r
        print(row(n, r), flush=True)
    return out


def row(n: int, r: dict) -> str:
    if "error" in r:
        return f"fleet N={n}: {r['error']} after {r['wall_s']:.0f} s"
    busy, idle = r["busy"], r["idle"]
    cpu = r["cpu_s"] / max(r["ticks_all"], 1) * 1e3
    return (f"fleet N={n:>3} ({r['processes']} processes, {r['agents_per_process']} agents each): "
            f"start {r['start_s']:.1f} s, idle {idle.get('ticks_per_s') or 0:.1f} ticks/s, busy "
            f"{busy.get('ticks_per_s') or 0:.1f} ticks/s (median {busy.get('median_ms', 0):.0f} ms), "
            f"CPU {cpu:.0f} ms per tick (start-up included){', LOSS' if r['loss_lines'] else ''}\n"
            f"  busy tick intervals, ms (those its ticks/s counts): {[round(g * 1e3) for g in r['busy_gaps']]}")


def fleet_figures(fleets: dict, busy_median_n10_ms, fanout10_ms) -> dict:
    """The JSON figures of issue 16, each against its target (printed)."""
    out = {"busy_tick_over_floor_n10": None if not (busy_median_n10_ms and fanout10_ms)
           else round(busy_median_n10_ms / (2 * fanout10_ms), 2)}
    for n, r in fleets.items():
        ok = "error" not in r
        out[f"start_s_n{n}"] = round(r["start_s"], 1) if ok and r["start_s"] else None
        out[f"busy_ticks_per_s_n{n}"] = round(r["busy"]["ticks_per_s"], 2) if ok and r["busy"].get("ticks_per_s") else None
        out[f"idle_ticks_per_s_n{n}"] = round(r["idle"]["ticks_per_s"], 2) if ok and r["idle"].get("ticks_per_s") else None
        out[f"cpu_ms_per_tick_n{n}"] = round(r["cpu_s"] / max(r["ticks_all"], 1) * 1e3) if ok else None
        out[f"processes_n{n}"] = r.get("processes")
        out[f"loss_lines_n{n}"] = r.get("loss_lines")
    for key, (op, target) in TARGETS.items():
        v = out.get(key)
        if v is not None:
            met = v <= target if op == "<=" else v >= target
            print(f"{key} = {v} (target {op} {target}): {'met' if met else 'NOT met'}", flush=True)
    return out

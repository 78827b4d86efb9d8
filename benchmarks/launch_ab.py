"""Busy and idle lockstep ticks of the default launch, for an A/B between two checkouts.

R launches of `python -m uav_crowd_bringup.launcher --uavs N` (system_ticks.run_system: signed,
views on, its idle and busy episodes), each with the launcher options given after `--`;
prints each launch's busy and idle median tick and, last, the median busy tick over all of
them. Run it once per checkout, in turn, on the same machine in the same hour.
Usage: python benchmarks/launch_ab.py LABEL [--uavs 10] [--repeats 2] [-- LAUNCHER OPTIONS]
"""
from __future__ import annotations

import argparse
import pathlib
import statistics
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import system_ticks  # noqa: E402  (its environment: loopback discovery, a domain of its own)


def main() -> None:
    argv = sys.argv[1:]
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("label")
    parser.add_argument("--uavs", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=2)
    a = parser.parse_args(argv[:argv.index("--")] if "--" in argv else argv)
    system_ticks.stopping.stop_on_signals()
    run = system_ticks.stopping.run
    system_ticks.stopping.run = lambda cmd, **kw: run(cmd + extra if "uav_crowd_bringup.launcher" in cmd else cmd, **kw)
    tmp = pathlib.Path(tempfile.mkdtemp())
    scenarios = system_ticks.write_scenarios(tmp / "scen", a.uavs, 200)
    busy = []
    for k in range(a.repeats):
        r = system_ticks.run_system("processes", a.uavs, 200, tmp, timeout_s=240, tag=f"_{k}", scenarios=scenarios)
        if "error" in r or not r.get("busy_gaps"):
            raise SystemExit(f"{a.label} launch {k}: {r.get('error', 'no busy ticks')}")
        busy += r["busy_gaps"]
        print(f"{a.label} launch {k}: busy median {statistics.median(r['busy_gaps']) * 1e3:.1f} ms, "
              f"idle median {r['idle']['median_ms']:.1f} ms, CPU of all processes {r['cpu_s']:.1f} s", flush=True)
    print(f"{a.label}: busy tick median {statistics.median(busy) * 1e3:.2f} ms over {len(busy)} ticks "
          f"of {a.repeats} launches (N = {a.uavs})")


if __name__ == "__main__":
    main()

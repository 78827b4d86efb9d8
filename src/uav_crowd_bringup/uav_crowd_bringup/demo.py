"""`make demo`: the whole system on the embedded default scenario, recorded to MCAP.

The world, orchestrator, planner and N UAV agents (default 5) start as separate processes,
play the episodes in lockstep, the world prints the metrics table, and the recording is
summarized. `make demo ARGS="--uavs 3 --episodes 5 --method centralized_dqn"` varies it.
"""
from __future__ import annotations

import argparse
import pathlib
import sys
import time

from uav_crowd_bringup.launcher import Launcher, launch_environment
from uav_crowd_bringup.system import add_system_arguments, check_live, system_environment, system_specs


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__.splitlines()[0])
    parser.add_argument("--domain-id", type=int, default=None)
    add_system_arguments(parser)
    parser.set_defaults(episodes=3)
    args = parser.parse_args(argv)
    if not args.record:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        args.record = str(pathlib.Path("recordings") / f"demo-{stamp}.mcap")
    pathlib.Path(args.record).parent.mkdir(parents=True, exist_ok=True)
    specs = system_specs(args)
    try:
        check_live(args)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    status = Launcher(specs, system_environment(launch_environment(args.domain_id))).run()
    if status != 0:
        print(f"demo: failed (exit status {status})")
        return status
    from sim_world.recording.summary import summarize

    print(summarize(args.record).format())
    print(f"demo: {args.episodes} episodes of '{args.method}' with {args.uavs} UAVs; "
          f"recording in {args.record}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""`make demo`: bring the whole system up on the embedded default scenario."""
from __future__ import annotations

import argparse
import sys

from uav_crowd_bringup.launcher import Launcher, launch_environment
from uav_crowd_bringup.system import add_system_arguments, system_specs


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__)
    parser.add_argument("--domain-id", type=int, default=None)
    add_system_arguments(parser)
    args = parser.parse_args(argv)
    args.param = ["world:exit_after_discovery=true", *args.param]
    specs = system_specs(args)
    status = Launcher(specs, launch_environment(args.domain_id)).run()
    print("demo: all nodes found each other and stopped cleanly" if status == 0
          else f"demo: failed (exit status {status})")
    return status


if __name__ == "__main__":
    sys.exit(main())

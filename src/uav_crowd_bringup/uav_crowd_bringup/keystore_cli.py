"""keystore: create a keystore for the system (an operator root, enclaves, the policy file).

    keystore create DIR --uavs N     enclaves world, orchestrator, planner, uav_0..uav_N-1
    keystore list DIR                identities, roles, and the policy's rules
Then launch with `launch --keystore DIR` (or export UAV_CROWD_KEYSTORE=DIR for nodes started
by hand; each node reads its own enclave, named after the node). README: "Keys and policy".
"""
from __future__ import annotations

import argparse
import atexit
import shutil
import sys
import tempfile
from typing import Optional

from edge_orchestrator.core.enrolment import enrolment
from uav_crowd_common.security.keystore import Keystore, create_keystore, system_identities


def create_system_keystore(path: str, n_uavs: int) -> None:
    """The keystore one launch of `n_uavs` UAVs needs (a fresh operator secret inside)."""
    create_keystore(path, system_identities(n_uavs), enrol=enrolment())


def throwaway_keystore(n_uavs: int) -> str:
    """A keystore for one launch in a private temporary folder, removed when this process ends."""
    path = tempfile.mkdtemp(prefix="uav_crowd_keystore_")
    atexit.register(shutil.rmtree, path, ignore_errors=True)
    create_system_keystore(path, n_uavs)
    print(f"[launch] no --keystore: made a throwaway keystore for this launch ({n_uavs} UAVs)",
          flush=True)
    return path


def _list(path: str) -> None:
    ks = Keystore(path, "world")
    directory = ks.directory()   # checks the root's signature
    for ident, role in sorted(directory.roles.items()):
        print(f"{ident:16s} {role}")
    for name, rule in sorted(ks.policy().rules.items()):
        who = rule.publish or rule.request
        print(f"{name:32s} {'publish' if rule.publish else 'request'} {','.join(who)}"
              + (f"  serve {','.join(rule.serve)}" if rule.serve else "")
              + (f"  bind {rule.bind}" if rule.bind else ""))


def main(argv: Optional[list] = None) -> int:
    parser = argparse.ArgumentParser(prog="keystore", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    create = sub.add_parser("create", help="create a keystore directory")
    create.add_argument("dir")
    create.add_argument("--uavs", type=int, default=5, help="UAV enclaves uav_0.. (default 5)")
    show = sub.add_parser("list", help="identities and policy of a keystore")
    show.add_argument("dir")
    args = parser.parse_args(argv)
    try:
        if args.command == "create":
            if args.uavs < 1:
                raise ValueError(f"--uavs: must be >= 1, got {args.uavs}")
            create_system_keystore(args.dir, args.uavs)
            print(f"keystore {args.dir}: {args.uavs + 3} enclaves, policy.json; the operator "
                  f"root key is {args.dir}/operator/root.key (keep it off the nodes' machines)")
        else:
            _list(args.dir)
    except (ValueError, OSError) as err:
        print(f"keystore: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

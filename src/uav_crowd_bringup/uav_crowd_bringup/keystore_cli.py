"""keystore: create a keystore for the system (an operator root, enclaves, the policy file).

    keystore create DIR --uavs N     enclaves world, orchestrator, planner, uav_0..uav_N-1
    keystore list DIR                identities, roles, and the policy's rules
    keystore split DIR OUT --uavs N  one secret per container role: OUT/world, OUT/orchestrator,
                                     OUT/planner, OUT/agents (uav_0..uav_N-1), each with only
                                     its enclaves, the public part and the policy
Then launch with `launch --keystore DIR` (or export UAV_CROWD_KEYSTORE=DIR for nodes started
by hand; each node reads its own enclave, named after the node). README: "Keys and policy".
"""
from __future__ import annotations

import argparse
import atexit
import os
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


def split_keystore(path: str, out: str, n_uavs: int) -> dict:
    """One folder per container role under `out` (absent or empty), each a keystore that
    holds only the enclaves of that role (uav_crowd_bringup.service.enclaves_of), the public
    part and the policy: never operator/. Returns {role: folder}."""
    from uav_crowd_bringup.service import ROLES, enclaves_of

    if os.path.exists(out) and os.listdir(out):
        raise ValueError(f"keystore split: {out} exists and is not empty")
    made = {}
    for role in (r for r in ROLES if ROLES[r].keys):
        dest = os.path.join(out, role)
        os.makedirs(os.path.join(dest, "enclaves"), mode=0o700)
        shutil.copytree(os.path.join(path, "public"), os.path.join(dest, "public"))
        shutil.copy2(os.path.join(path, "policy.json"), dest)
        for enclave in sorted(enclaves_of(role, n_uavs)):
            src = os.path.join(path, "enclaves", enclave)
            if not os.path.isdir(src):
                raise ValueError(f"keystore split: {path} has no enclave {enclave!r} (--uavs {n_uavs})")
            shutil.copytree(src, os.path.join(dest, "enclaves", enclave))   # modes kept (0600 keys)
        made[role] = dest
    return made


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
    split = sub.add_parser("split", help="one secret per container role (docker/compose.yaml)")
    split.add_argument("dir")
    split.add_argument("out")
    split.add_argument("--uavs", type=int, default=5, help="the agents' enclaves uav_0.. (default 5)")
    args = parser.parse_args(argv)
    try:
        if args.command == "create":
            if args.uavs < 1:
                raise ValueError(f"--uavs: must be >= 1, got {args.uavs}")
            create_system_keystore(args.dir, args.uavs)
            print(f"keystore {args.dir}: {args.uavs + 3} enclaves, policy.json; the operator "
                  f"root key is {args.dir}/operator/root.key (keep it off the nodes' machines)")
        elif args.command == "split":
            for role, folder in split_keystore(args.dir, args.out, args.uavs).items():
                print(f"{role:13s} {folder}")
        else:
            _list(args.dir)
    except (ValueError, OSError) as err:
        print(f"keystore: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

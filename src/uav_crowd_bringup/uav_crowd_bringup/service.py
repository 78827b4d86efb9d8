"""service ROLE [launcher options]: the container image's entry point, one role per container.

    world         the world (and its recorder: --record on the data volume); no viz
    orchestrator  the edge orchestrator (its ledger on the data volume)
    planner       the route planner
    agents        the UAV agents, K to a process (--agents-per-process)
    viz           the viz node (and with --live [HOST:]PORT the Foxglove server)
Before anything starts it checks what the container was given and exits (2) with one line
naming what is missing: the keystore secret (/run/secrets/keystore), a secret that holds
another role's keys (each role gets only its own: `keystore split`), or a data volume (/data)
that is not writable. Then it runs the launcher for its role with that keystore. The checks
import no rclpy, so they are tested without a container engine.
Environment: UAV_CROWD_UAVS, _SEED, _EPISODES, _METHOD (the launch's --uavs, --seed,
--episodes, --method) and UAV_CROWD_LAUNCH_ARGS (more launcher options, shell-quoted), which
docker/compose.yaml sets once for every service.
"""
from __future__ import annotations

import os
import shlex
import sys
import tempfile
from dataclasses import dataclass
from typing import Optional

SECRET = "/run/secrets/keystore"
DATA = "/data"
PUBLIC_FILES = ("public/identities.json", "public/identities.sig", "policy.json")
FROM_ENV = (("UAV_CROWD_UAVS", "--uavs"), ("UAV_CROWD_SEED", "--seed"),
            ("UAV_CROWD_EPISODES", "--episodes"), ("UAV_CROWD_METHOD", "--method"))


@dataclass(frozen=True)
class Role:
    nodes: str                 # the launcher's --nodes
    keys: bool = True          # holds enclaves (the viz node signs nothing)
    writes: bool = False       # writes the data volume
    options: tuple = ()        # launcher options of the role


ROLES = {
    # the viz runs in its own container; the world still waits for it (its topics recorded)
    "world": Role("world", writes=True, options=("--no-viz", "--param", "world:wait_for_viz=true")),
    "orchestrator": Role("orchestrator", writes=True),
    "planner": Role("planner"),
    "agents": Role("agents"),
    "viz": Role("viz", keys=False),
}


def enclaves_of(role: str, n_uavs: int) -> set:
    """The enclaves (node names) a role's container holds keys for."""
    if role == "agents":
        return {f"uav_{i}" for i in range(n_uavs)}
    return {role} if ROLES[role].keys else set()


def keystore_problem(role: str, path: str, n_uavs: int) -> str:
    """'' when `path` is the keystore secret of `role` and nothing more; else what is wrong."""
    enclaves = os.path.join(path, "enclaves")
    if not os.path.isdir(enclaves):
        return (f"missing keystore secret: {path} has no enclaves/ (mount the {role} keys of "
                f"`keystore split` there; docker/compose.yaml secrets)")
    held = set(os.listdir(enclaves))
    own = enclaves_of(role, n_uavs)
    others = sorted(held - own)
    if not held & own:
        return (f"keystore secret {path} holds {', '.join(others) or 'no'} keys, not the "
                f"{role}'s ({', '.join(sorted(own))}): mount the {role} secret")
    if others:
        return (f"keystore secret {path} also holds other roles' keys ({', '.join(others)}): "
                f"each service gets only its own (`keystore split`)")
    missing = sorted(own - held)
    if missing:
        return f"keystore secret {path} lacks the keys of {', '.join(missing)} (--uavs {n_uavs})"
    if os.path.exists(os.path.join(path, "operator")):
        return f"keystore secret {path} holds operator/ (the root key never goes to a node)"
    for name in PUBLIC_FILES + tuple(f"enclaves/{e}/key.pem" for e in sorted(own)):
        file = os.path.join(path, name)
        if not os.path.isfile(file):
            return f"keystore secret {path} lacks {name}"
        try:   # opened, not os.access: the effective user is the one that will read it
            with open(file, "rb"):
                pass
        except PermissionError:
            return (f"keystore secret {path}: {name} is not readable by uid {os.geteuid()} "
                    "(chown the secret to the image's user)")
    return ""


def volume_problem(path: str) -> str:
    """'' when `path` is a folder this process can create files in (a probe file, removed)."""
    if not os.path.isdir(path):
        return f"missing data volume: {path} is not a folder (mount a volume there)"
    try:
        with tempfile.NamedTemporaryFile(dir=path, prefix=".write-probe-"):
            pass
    except OSError as err:
        return f"data volume {path} is not writable ({err.strerror}): mount it read-write"
    return ""


def launch_argv(role: str, argv: list, env: dict, keystore: str) -> list:
    """The launcher's arguments for one role: its nodes and options, the keystore, the
    launch's settings from the environment, then the container's own options."""
    spec = ROLES[role]
    out = ["--nodes", spec.nodes, *spec.options]
    if spec.keys:
        out += ["--keystore", keystore]
    for var, option in FROM_ENV:
        if env.get(var):
            out += [option, env[var]]
    return out + shlex.split(env.get("UAV_CROWD_LAUNCH_ARGS", "")) + list(argv)


def n_uavs_of(args: list) -> int:
    """--uavs of a launcher command line (the last one wins, as argparse), default 5."""
    value = 5
    for i, arg in enumerate(args):
        if arg == "--uavs" and i + 1 < len(args):
            value = int(args[i + 1])
        elif arg.startswith("--uavs="):
            value = int(arg.split("=", 1)[1])
    return value


def problem(role: str, args: list, env: dict) -> str:
    """The first thing that keeps `role` from starting with launcher arguments `args`, or ''."""
    spec = ROLES[role]
    keystore = env.get("UAV_CROWD_SECRET_DIR", SECRET)
    try:
        n_uavs = n_uavs_of(args)
    except ValueError:
        return "--uavs: not a number"
    if spec.keys:
        found = keystore_problem(role, keystore, n_uavs)
        if found:
            return found
    if spec.writes:
        return volume_problem(env.get("UAV_CROWD_DATA", DATA))
    return ""


def main(argv: Optional[list] = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv else 2
    if argv[0] not in ROLES:
        print(f"service: unknown role {argv[0]!r} (choose from {', '.join(ROLES)})", file=sys.stderr)
        return 2
    role, rest = argv[0], argv[1:]
    env = dict(os.environ)
    args = launch_argv(role, rest, env, env.get("UAV_CROWD_SECRET_DIR", SECRET))
    found = problem(role, args, env)
    if found:
        print(f"service {role}: {found}", file=sys.stderr, flush=True)
        return 2
    print(f"[service] {role}: checks passed; launch {' '.join(args)}", flush=True)
    os.execv(sys.executable, [sys.executable, "-m", "uav_crowd_bringup.launcher", *args])
    return 0   # not reached


if __name__ == "__main__":
    sys.exit(main())

"""Run docker/compose.yaml's services with `podman run`, one container each, where no compose
tool is installed (podman-compose is not in Debian 12's archive at a version we pin).

It reads the part of the compose format the file uses: image, command, environment,
volumes (named and ro), secrets (file-based, mounted read-only at /run/secrets/TARGET),
network_mode host, ipc, ulimits, `${VAR:-default}` interpolation and YAML merge keys. A
service's network and environment can be overridden (the two-namespace run puts services in
`ns:/run/netns/NAME`). Docker users run the same file with `docker compose`.

    python tools/compose_run.py config   # the services as podman commands, nothing started
"""
from __future__ import annotations

import os
import pathlib
import re
import shlex
import subprocess
import sys

import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
COMPOSE = ROOT / "docker" / "compose.yaml"
PODMAN = ["podman", "--runtime", "runc"]   # crun refuses this host's hybrid cgroups
_VAR = re.compile(r"\$\$|\$\{(\w+)(?::?-([^}]*))?\}|\$(\w+)")


def interpolate(text: str, env: dict) -> str:
    """Compose's variable substitution: ${VAR}, ${VAR:-default}, ${VAR-default}, $VAR, $$."""
    def one(m):
        if m.group(0) == "$$":
            return "$"
        name = m.group(1) or m.group(3)
        value = env.get(name)
        return value if value not in (None, "") else (m.group(2) or "")
    return _VAR.sub(one, text)


def _walk(node, env):
    if isinstance(node, str):
        return interpolate(node, env)
    if isinstance(node, list):
        return [_walk(x, env) for x in node]
    if isinstance(node, dict):
        return {k: _walk(v, env) for k, v in node.items()}
    return node


def load(path=COMPOSE, env=None) -> dict:
    """The compose file with its anchors merged and its variables substituted."""
    return _walk(yaml.safe_load(pathlib.Path(path).read_text()), dict(os.environ if env is None else env))


def run_args(doc: dict, name: str, project: str, path=COMPOSE, network: str = "",
             env: dict | None = None, volume_mode: str = "", secret_from: str | None = None) -> list:
    """`podman run` arguments (after `run`) for one service, detached, named PROJECT-NAME.
    network: another network (then no shared IPC either: another host); volume_mode ":ro"
    mounts the volumes read-only; secret_from: another service's secrets ('' none), as a
    misconfigured deployment would (the entry point's checks refuse both)."""
    svc = doc["services"][name]
    args = ["-d", "--name", f"{project}-{name}"]
    args += ["--network", network or ("host" if svc.get("network_mode") == "host" else "bridge")]
    if svc.get("ipc") and not network:
        args += ["--ipc", svc["ipc"]]
    for limit, value in (svc.get("ulimits") or {}).items():
        args += ["--ulimit", f"{limit}={value['soft']}:{value['hard']}" if isinstance(value, dict) else f"{limit}={value}"]
    environment = dict(svc.get("environment") or {})
    environment.update(env or {})
    for key, value in environment.items():
        args += ["-e", f"{key}={value}"]
    for volume in svc.get("volumes") or []:
        src, _, rest = volume.partition(":")
        named = not src.startswith((".", "/"))
        host = f"{project}_{src}" if named else str((pathlib.Path(path).parent / src).resolve())
        args += ["-v", f"{host}:{rest}{volume_mode}"]
    secrets = doc.get("secrets") or {}
    given = svc if secret_from is None else doc["services"].get(secret_from, {})
    for secret in given.get("secrets") or []:
        source = secret if isinstance(secret, str) else secret["source"]
        target = source if isinstance(secret, str) else secret.get("target", source)
        file = (pathlib.Path(path).parent / secrets[source]["file"]).resolve()
        args += ["-v", f"{file}:{target if target.startswith('/') else '/run/secrets/' + target}:ro"]
    command = svc.get("command") or []
    return [*args, svc["image"], *(shlex.split(command) if isinstance(command, str) else command)]


def podman(*args, check=True, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([*PODMAN, *args], check=check, capture_output=True, text=True, timeout=300, **kw)


def down(doc: dict, project: str, keep_volumes: bool = False) -> None:
    """Stop and remove the project's containers (and its named volumes unless kept)."""
    for name in doc["services"]:
        podman("rm", "-f", "-t", "10", f"{project}-{name}", check=False)
    if not keep_volumes:
        for volume in doc.get("volumes") or {}:
            podman("volume", "rm", "-f", f"{project}_{volume}", check=False)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] != ["config"]:
        print(__doc__)
        return 2
    doc = load()
    for name in doc["services"]:
        print(shlex.join([*PODMAN, "run", *run_args(doc, name, "uav-crowd")]))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""`make image`: build docker/Dockerfile as uav-crowd:latest with whichever engine works here.

Docker when its daemon answers (`docker info`; a client alone is not an engine), else podman
with the runc runtime and ulimits within the host's hard limits (crun refuses a hybrid cgroup
layout; podman's default ulimits exceed ours: ../shared/CONTAINERS.md). Where no registry
serves debian:bookworm, the base is made with debootstrap and imported as
localhost/debian:bookworm. pip inside the build gets the host's settings (`pip config list`)
as build arguments, and the files they name as read-only build volumes: never a layer.
Prints one JSON line: engine, build_s, image_mb, cold (whether the image was absent), base_s.
The line is also kept in build/image/last.json for `make container-demo`.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
IMAGE = "uav-crowd:latest"
LOCAL_BASE = "localhost/debian:bookworm"
RECORD = ROOT / "build" / "image" / "last.json"
CERT_IN_BUILD = "/run/host-pip/ca.crt"
ULIMITS = ["--ulimit", "nofile=20000:20000", "--ulimit", "nproc=20000:20000"]


def engine() -> list[str]:
    """The command prefix of a working engine: docker if its daemon answers, else podman."""
    for cmd in (["docker"], ["podman", "--runtime", "runc"]):
        if shutil.which(cmd[0]) and subprocess.run([*cmd, "info"], capture_output=True, timeout=60).returncode == 0:
            return cmd
    raise SystemExit("image: no container engine answers `docker info` or `podman info` "
                     "(apt-get install podman runc debootstrap; docs/running.md)")


def is_podman(cmd: list[str]) -> bool:
    return cmd[0] == "podman"


def has_image(cmd: list[str], name: str) -> bool:
    return subprocess.run([*cmd, "image", "exists" if is_podman(cmd) else "inspect", name],
                          capture_output=True, timeout=60).returncode == 0


def base_image(cmd: list[str]) -> tuple[str, float]:
    """(the base to build from, seconds spent making it): debian:bookworm if present or
    pullable, else the debootstrap one (made once)."""
    t0 = time.monotonic()
    if has_image(cmd, LOCAL_BASE):
        return LOCAL_BASE, 0.0
    # fully qualified: podman would resolve a short name to the local one above, or ask
    remote = "docker.io/library/debian:bookworm"
    if has_image(cmd, remote) or subprocess.run([*cmd, "pull", remote], capture_output=True,
                                                timeout=300).returncode == 0:
        return remote, time.monotonic() - t0
    if not shutil.which("debootstrap"):
        raise SystemExit("image: no registry serves debian:bookworm and debootstrap is not installed")
    print("[image] no registry: making debian:bookworm with debootstrap (about 1 minute)", flush=True)
    with tempfile.TemporaryDirectory(prefix="uavc-rootfs-", dir="/var/tmp") as tmp:
        rootfs = os.path.join(tmp, "rootfs")
        subprocess.run(["debootstrap", "--variant=minbase", "bookworm", rootfs],
                       check=True, stdout=subprocess.DEVNULL)
        tar = subprocess.Popen(["tar", "-C", rootfs, "-c", "."], stdout=subprocess.PIPE)
        subprocess.run([*cmd, "import", "-", LOCAL_BASE], stdin=tar.stdout, check=True,
                       stdout=subprocess.DEVNULL)
        tar.wait()
    return LOCAL_BASE, time.monotonic() - t0


def pip_settings() -> tuple[list[str], list[str]]:
    """(build arguments, volumes) carrying the host's pip settings into the build stage:
    PIP_CERT, PIP_FIND_LINKS, PIP_EXTRA_INDEX_URL and each local path they name."""
    out = subprocess.run([sys.executable, "-m", "pip", "config", "list"], capture_output=True,
                         text=True, timeout=60).stdout
    conf: dict[str, str] = {}
    for line in out.splitlines():   # global.cert='...'  or  :env:.find-links='...'
        key, _, value = line.partition("=")
        name = key.rsplit(".", 1)[-1]
        if name in ("cert", "find-links", "extra-index-url"):
            conf[name] = value.strip("'\"")
    args, paths = [], set()
    cert = conf.pop("cert", "")
    volumes = []
    if cert:   # beside the image's own bundle, which ca-certificates writes during the build
        args += ["--build-arg", f"PIP_CERT={CERT_IN_BUILD}"]
        volumes += ["-v", f"{cert}:{CERT_IN_BUILD}:ro"]
    for name, value in conf.items():
        args += ["--build-arg", f"PIP_{name.upper().replace('-', '_')}={value}"]
        for item in value.split():
            path = item.removeprefix("file://")
            if path.startswith("/") and os.path.exists(path):
                # an index folder /opt/pypi/simple: mount its parent, where its links point
                paths.add(str(pathlib.Path(path).parent) if path.endswith("/simple") else path)
    return args, volumes + [v for p in sorted(paths) for v in ("-v", f"{p}:{p}:ro")]


def image_mb(cmd: list[str]) -> float:
    size = subprocess.run([*cmd, "image", "inspect", "--format", "{{.Size}}", IMAGE],
                          capture_output=True, text=True, check=True, timeout=60).stdout
    return round(int(size.strip()) / 1e6, 1)


def build(cmd: list[str], source_change: bool = False) -> dict:
    cold = not has_image(cmd, IMAGE)
    base, base_s = base_image(cmd)
    args = ["--build-arg", f"BASE={base}"]
    if source_change:   # as if a source file changed: the source layers rebuild, the rest is cached
        args += ["--build-arg", f"SOURCE_REVISION={time.time_ns()}"]
    volumes = []
    if is_podman(cmd):   # Docker's build takes no volumes: it uses the Dockerfile's pip defaults
        pip_args, volumes = pip_settings()
        args += pip_args + ["--network", "host", *ULIMITS]
    t0 = time.monotonic()
    subprocess.run([*cmd, "build", *args, *volumes, "-f", "docker/Dockerfile", "-t", IMAGE, "."],
                   cwd=ROOT, check=True)
    result = {"engine": cmd[0], "build_s": round(time.monotonic() - t0 + base_s, 1),
              "image_mb": image_mb(cmd), "cold": cold, "source_change": source_change,
              "base": base, "base_s": round(base_s, 1)}
    RECORD.parent.mkdir(parents=True, exist_ok=True)
    history = json.loads(RECORD.read_text()) if RECORD.exists() else {}
    history["cold" if cold else ("source_change" if source_change else "warm")] = result
    RECORD.write_text(json.dumps(history, indent=1) + "\n")
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="image", description=__doc__.splitlines()[0])
    parser.add_argument("--source-change", action="store_true",
                        help="rebuild as after a change of src/ only (times the warm rebuild)")
    args = parser.parse_args(argv)
    try:
        print(json.dumps(build(engine(), args.source_change)), flush=True)
    except subprocess.CalledProcessError as err:
        print(f"image: {' '.join(err.cmd[:3])} ... failed (exit {err.returncode})", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

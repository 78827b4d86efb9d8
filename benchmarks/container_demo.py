"""`make container-demo`: docker/compose.yaml's services as podman containers, checked.

1. the image: `make image` has built it (cold build_s from its record); a rebuild as after a
   source-only change times the warm build (tools/image.py --source-change);
2. bad input: the world started without its secret, with the orchestrator's keys, and with a
   read-only volume; each must exit at once (2) with one line, the volume left empty;
3. the demo: every service in its own container on the host network (LOCALHOST discovery, a
   domain id of its own), the same seed and scenario as `make demo`; start_s is the time from
   the first `podman run` until the world's first tick (its "discovered all peers" line);
   the recording and the ledger on the volume are read back: the per-episode metrics must
   equal the in-process runner's (the runner equals `make demo`: tests/system/test_parity.py)
   and `make demo`'s, run here for the same seed (metrics_equal_make_demo), and the ledger's
   hash chain must verify;
4. with --two-hosts (or --both) the same with the edge services in one network namespace and
   the agents in another, joined by a veth pair, SUBNET discovery over UDP, one keystore.
The last line is one JSON line: image_mb, build_s (cold, warm), start_s, metrics_equal,
ledger_ok (and two_hosts). Root only (podman, network namespaces).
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
import threading
import time

_ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(_ROOT / "tools"))
sys.path.insert(0, str(_ROOT / "benchmarks"))

import compose_run  # noqa: E402
import netns  # noqa: E402
import results_out  # noqa: E402
from compose_run import podman  # noqa: E402

IMAGE_UID = 1000   # the image's user (docker/Dockerfile): it must read its secret
EDGE = ("world", "orchestrator", "planner", "viz")
# the waits a launch compared with the runner uses (tests/launched.py PATIENT), on the roles
# that have them: a late answer on 2 loaded cores must not change an episode
TICK_WAIT = "--param all:tick_timeout_s=40.0 --param all:first_tick_timeout_s=60.0"
PATIENT = {"world": TICK_WAIT, "orchestrator": TICK_WAIT,
           "agents": "--param all:planner_timeout_s=30 " + TICK_WAIT}
FIRST_TICK = "discovered all"


def keys_for(tmp: str, n_uavs: int) -> str:
    """One keystore, split into the four role secrets, owned by the image's user."""
    from uav_crowd_bringup.keystore_cli import create_system_keystore, split_keystore

    create_system_keystore(os.path.join(tmp, "all"), n_uavs)
    out = os.path.join(tmp, "keys")
    split_keystore(os.path.join(tmp, "all"), out, n_uavs)
    subprocess.run(["chown", "-R", f"{IMAGE_UID}:{IMAGE_UID}", out], check=True)
    return out


def volume_dir(project: str) -> pathlib.Path:
    return pathlib.Path(podman("volume", "inspect", "--format", "{{.Mountpoint}}", f"{project}_recordings").stdout.strip())


def bad_inputs(doc: dict, project: str) -> dict:
    """Each misconfiguration: its exit code, its line, how long it ran; the volume untouched."""
    cases = {"missing_secret": dict(secret_from=""), "other_roles_keys": dict(secret_from="orchestrator"),
             "read_only_volume": dict(volume_mode=":ro")}
    podman("volume", "create", f"{project}_recordings", check=False)
    out = {}
    for case, how in cases.items():
        args = compose_run.run_args(doc, "world", project, **how)
        t0 = time.monotonic()
        done = podman("run", "--rm", *args[args.index("--name") + 2:], check=False)   # not detached
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        out[case] = {"exit": done.returncode, "s": round(time.monotonic() - t0, 1),
                     "line": lines[-1] if lines else ""}
    left = sorted(p.name for p in volume_dir(project).iterdir())
    ok = all(c["exit"] == 2 and c["line"].startswith("service world:") and c["s"] < 30 for c in out.values())
    podman("volume", "rm", "-f", f"{project}_recordings", check=False)
    return {"ok": ok and not left, "volume_left": left, **out}


class Follow:
    """A container's log lines as they come, each with the time it was read."""

    def __init__(self, name: str):
        self.lines: list = []
        self.proc = subprocess.Popen([*compose_run.PODMAN, "logs", "-f", name], stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True)
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.append((time.monotonic(), line.rstrip("\n")))

    def first(self, text: str):
        return next((t for t, line in self.lines if text in line), None)


def run_demo(a, keys: str, project: str, networks: dict, extra_env: dict) -> dict:
    """Start every service, wait for the world to finish, read the volume back."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(a.domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               UAV_CROWD_KEYS=keys, UAV_CROWD_RUN="demo", UAV_CROWD_UAVS=str(a.uavs),
               UAV_CROWD_SEED=str(a.seed), UAV_CROWD_EPISODES=str(a.episodes),
               UAV_CROWD_AGENTS_PER_PROCESS=str(a.agents_per_process))
    doc = compose_run.load(env=env)
    extra_env = {name: {**extra_env.get(name, {}), "UAV_CROWD_LAUNCH_ARGS": PATIENT.get(name, "")}
                 for name in doc["services"]}
    compose_run.down(doc, project)
    order = ["world", *[s for s in doc["services"] if s != "world"]]
    t0 = time.monotonic()
    try:
        for name in order:
            podman("run", *compose_run.run_args(doc, name, project, network=networks.get(name, ""),
                                                env=extra_env.get(name)))
        world = Follow(f"{project}-world")
        done = subprocess.run([*compose_run.PODMAN, "wait", f"{project}-world"], capture_output=True,
                              text=True, timeout=a.timeout)
        wall_s = time.monotonic() - t0
        world.proc.wait(timeout=30)
        codes = {}
        for name in order[1:]:
            podman("stop", "-t", "15", f"{project}-{name}", check=False)
        for name in order:
            codes[name] = int(podman("inspect", "--format", "{{.State.ExitCode}}", f"{project}-{name}").stdout)
        logs = {name: logs_of(f"{project}-{name}") for name in order}
        data = volume_dir(project)
        result = check_volume(a, data, logs)
    finally:
        keep = pathlib.Path(a.logs) if a.logs else None
        if keep and "logs" in locals():
            keep.mkdir(parents=True, exist_ok=True)
            for name, text in logs.items():
                (keep / f"{project}-{name}.log").write_text(text)
        compose_run.down(doc, project)
    first = world.first(FIRST_TICK)
    return {"start_s": round(first - t0, 1) if first else None, "wall_s": round(wall_s, 1),
            "world_exit": int(done.stdout.strip() or -1), "exit_codes": codes, **result}


def logs_of(container: str) -> str:
    done = subprocess.run([*compose_run.PODMAN, "logs", container], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=120)
    return done.stdout


def check_volume(a, data: pathlib.Path, logs: dict) -> dict:
    from edge_orchestrator.conversions import metrics_from_msg
    from edge_orchestrator.core.ledger import verify
    from sim_world.core.scenario_io import resolve_scenarios
    from sim_world.recording.replay import iter_messages
    from uav_crowd_common import names
    from uav_crowd_eval.runner import run_batch

    bag, ledger = data / "demo.mcap", data / "demo.ledger.jsonl"
    ours = [metrics_from_msg(m) for _t, _type, m, _ in iter_messages(str(bag), [names.ORCH_METRICS])] if bag.exists() else []
    source = resolve_scenarios(None, n_uavs=a.uavs)[0]
    batch = [r.metrics for r in run_batch(source, a.seed, range(a.episodes), "proposed")]
    report = verify(str(ledger)) if ledger.exists() else None
    refused = sum(text.count("refused (") for text in logs.values())
    return {"metrics_equal": len(ours) == a.episodes and ours == batch, "episodes_recorded": len(ours),
            "_metrics": ours,
            "ledger_ok": bool(report and report.ok), "ledger_entries": report.entries if report else 0,
            "recording_mb": round(bag.stat().st_size / 1e6, 2) if bag.exists() else 0.0,
            "refused": refused}


def run_two_hosts(a, keys: str) -> dict:
    hosts = netns.make_hosts(f"k{os.getpid() % 10000}", f"10.214.{os.getpid() % 250}")
    (edge_ns, edge_ip, _), (fleet_ns, fleet_ip, _) = hosts
    subnet = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}
    networks = {s: f"ns:/run/netns/{edge_ns}" for s in EDGE} | {"agents": f"ns:/run/netns/{fleet_ns}"}
    env = {s: {**subnet, "ROS_STATIC_PEERS": fleet_ip} for s in EDGE} | {
        "agents": {**subnet, "ROS_STATIC_PEERS": edge_ip}}
    try:
        result = run_demo(a, keys, "uavc-2h", networks, env)
        # the only way between the two: the veth pair (the test's check that traffic crossed)
        result["rx_bytes"] = {"edge": netns.received_bytes(edge_ns), "fleet": netns.received_bytes(fleet_ns)}
        return result
    finally:
        netns.drop_hosts(hosts)


def demo_metrics(a, tmp: str) -> list:
    """`make demo`'s per-episode metrics for the same seed, scenario, fleet and episodes (its
    processes on this host, a domain id next to the containers')."""
    from edge_orchestrator.conversions import metrics_from_msg
    from sim_world.recording.replay import iter_messages
    from uav_crowd_common import names

    bag = os.path.join(tmp, "make-demo.mcap")
    cmd = [sys.executable, "-m", "uav_crowd_bringup.demo", "--seed", str(a.seed), "--uavs", str(a.uavs),
           "--episodes", str(a.episodes), "--record", bag, "--domain-id", str(a.domain_id + 1)]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, timeout=a.timeout,
                   env=dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"))
    return [metrics_from_msg(m) for _t, _type, m, _ in iter_messages(bag, [names.ORCH_METRICS])]


def body(a) -> int:
    from uav_crowd_common.seeds import by_role

    record = json.loads(compose_run.ROOT.joinpath("build/image/last.json").read_text()) \
        if (compose_run.ROOT / "build/image/last.json").exists() else {}
    load = round(os.getloadavg()[0], 1)   # the 2 cores are shared: the build times depend on it
    if not a.no_rebuild:
        subprocess.run([sys.executable, str(_ROOT / "tools" / "image.py"), "--source-change"], check=True,
                       stdout=subprocess.DEVNULL)
        record = json.loads((compose_run.ROOT / "build/image/last.json").read_text())
    image = record.get("source_change") or record.get("warm") or record.get("cold") or {}
    out = {"image_mb": image.get("image_mb"),
           "build_s": {"cold": record.get("cold", {}).get("build_s"),
                       "warm": record.get("source_change", {}).get("build_s")},
           "load_1min_before_build": load}
    tmp = tempfile.mkdtemp(prefix="uavc-demo-", dir="/var/tmp")
    try:
        keys = keys_for(tmp, a.uavs)
        doc = compose_run.load(env=dict(os.environ, UAV_CROWD_KEYS=keys))
        bad = bad_inputs(doc, "uavc-bad")
        print(json.dumps({"bad_input": bad}), flush=True)
        out["bad_input_ok"] = bad["ok"]
        reference = None if a.no_demo else demo_metrics(a, tmp)
        if reference is not None:
            print(json.dumps({"make_demo_episodes": len(reference)}), flush=True)
        if a.mode in ("host", "both"):
            demo = run_demo(a, keys, "uavc-demo", {}, {})
            ours = demo.pop("_metrics")
            print(json.dumps({"host_network": demo}), flush=True)
            out.update({k: demo[k] for k in ("start_s", "metrics_equal", "ledger_ok")})
            if reference is not None:
                out["metrics_equal_make_demo"] = ours == reference
        if a.mode in ("two-hosts", "both"):
            split = run_two_hosts(a, keys)
            ours = split.pop("_metrics")
            print(json.dumps({"two_namespaces": split}), flush=True)
            out["two_hosts"] = {k: split[k] for k in ("start_s", "metrics_equal", "ledger_ok")}
            if reference is not None:
                out["two_hosts"]["metrics_equal_make_demo"] = ours == reference
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    role = "evaluation" if a.seed >= 1_000_100 else "training"
    out.update({"uavs": a.uavs, "episodes": a.episodes, "seed": a.seed, "seeds": by_role(**{role: [a.seed]})})
    print(json.dumps(out), flush=True)
    checks = ("metrics_equal", "metrics_equal_make_demo", "ledger_ok")
    good = out["bad_input_ok"] and all(out.get(k, True) for k in checks) \
        and all(out.get("two_hosts", {}).get(k, True) for k in checks)
    return 0 if good else 1


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="container_demo", description=__doc__.splitlines()[0])
    parser.add_argument("--uavs", type=int, default=5)
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0, help="make demo's default: 0")
    parser.add_argument("--agents-per-process", default="auto")
    parser.add_argument("--domain-id", type=int, default=150 + os.getpid() % 50)
    parser.add_argument("--mode", choices=("host", "two-hosts", "both"), default="host")
    parser.add_argument("--two-hosts", dest="mode", action="store_const", const="two-hosts")
    parser.add_argument("--no-rebuild", action="store_true", help="skip the timed source-only rebuild")
    parser.add_argument("--no-demo", action="store_true", help="compare with the runner only, not `make demo`")
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds the world may run")
    parser.add_argument("--logs", default="", help="folder to keep every container's log in")
    results_out.add_out(parser)
    a = parser.parse_args(argv)
    return results_out.run(a.out, lambda: body(a), argv)


if __name__ == "__main__":
    sys.exit(main())

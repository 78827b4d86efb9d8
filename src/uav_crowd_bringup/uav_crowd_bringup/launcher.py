"""Start uav-crowd nodes the way `ros2 run` does, one process each, or all in one process.

Each node's executable is found through the ament index (`<prefix>/lib/<package>/<exe>`),
given `--ros-args` (node name, parameters, a parameters file, remappings), and run with
loopback-only discovery and a domain id of its own unless the caller's environment says
otherwise. Every output line is prefixed with its node's name. The launch ends on Ctrl-C
(SIGINT/SIGTERM), when a required node (the world) finishes, or when any node crashes, in
which case the exit status is non-zero and the crashed node is named.
"""
from __future__ import annotations

import argparse
import ctypes
import faulthandler
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, TextIO

from uav_crowd_common.teardown import TEARDOWN_SIGNAL

DEFAULT_STOP_TIMEOUT_S = 10.0   # 13 processes tearing down DDS at once on 2 loaded cores


@dataclass
class NodeSpec:
    """One node to start: what `ros2 run <package> <executable> --ros-args ...` would start."""

    package: str
    executable: str
    name: str
    parameters: dict = field(default_factory=dict)
    params_file: Optional[str] = None
    remappings: dict = field(default_factory=dict)
    required: bool = False  # the launch ends (cleanly) when this node exits with 0
    node_class: Optional[str] = None  # "module:Class" for the in-process mode
    derived: dict = field(default_factory=dict)  # the part of `parameters` set from launcher options
    members: list = field(default_factory=list)  # a container's nodes (uav_crowd_bringup.containers)


def find_executable(package: str, executable: str) -> Path:
    """Locate an executable exactly as `ros2 run` does: <package prefix>/lib/<package>/<exe>."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError as err:
        raise LookupError(f"package '{package}' not found in the ament index "
                          f"(AMENT_PREFIX_PATH); is the workspace built and sourced?") from err
    path = Path(prefix) / "lib" / package / executable
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise LookupError(f"no executable '{executable}' in package '{package}' ({path})")
    return path


def _format_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        import yaml

        # `-p k:=v` is read as YAML: a string that YAML reads as a number or bool ("0", "true")
        # is quoted so the node gets a string.
        try:
            plain = bool(value) and isinstance(yaml.safe_load(value), str)
        except yaml.YAMLError:
            plain = False
        return value if plain else "'" + value.replace("'", "''") + "'"
    return repr(value)


def ros_args(spec: NodeSpec) -> list[str]:
    """The `--ros-args` part of the command line for one node; for a container, one
    `--ros-args ... --` group per member node (what uav_agent.container reads)."""
    if spec.members:
        return [arg for member in spec.members for arg in (*ros_args(member), "--")]
    args = ["--ros-args", "-r", f"__node:={spec.name}"]
    if spec.params_file:
        args += ["--params-file", str(spec.params_file)]
    for key, value in spec.parameters.items():
        args += ["-p", f"{key}:={_format_value(value)}"]
    for src, dst in spec.remappings.items():
        args += ["-r", f"{src}:={dst}"]
    return args


def launch_environment(domain_id: Optional[int] = None, base: Optional[dict] = None) -> dict:
    """Environment for the nodes: loopback discovery and a domain id, unless already chosen."""
    env = dict(os.environ if base is None else base)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    elif "ROS_DOMAIN_ID" not in env:
        # Fast DDS maps domains 0..232 to ports; keep clear of 0 (everyone's default).
        env["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 200)
    env["PYTHONUNBUFFERED"] = "1"
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    return env


def join_line(env: dict) -> str:
    """Where this launch's nodes talk and how another shell joins them (printed first)."""
    domain, reach = env.get("ROS_DOMAIN_ID"), env.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
    return (f"ROS_DOMAIN_ID={domain} ROS_AUTOMATIC_DISCOVERY_RANGE={reach}; to join from another "
            f"shell: source tools/env.sh {domain}  (or: export ROS_DOMAIN_ID={domain} "
            f"ROS_AUTOMATIC_DISCOVERY_RANGE={reach})")


def _die_with_parent() -> None:
    """Children get SIGTERM if the launcher itself is killed, so nothing is left behind."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


class Launcher:
    """Owns the node processes of one launch."""

    def __init__(self, specs: list[NodeSpec], env: Optional[dict] = None,
                 stop_timeout_s: float = DEFAULT_STOP_TIMEOUT_S, out: TextIO = sys.stdout):
        names = [s.name for s in specs]
        if len(set(names)) != len(names):
            raise ValueError(f"node names must be unique, got {names}")
        self.specs = specs
        self.env = env if env is not None else launch_environment()
        self.stop_timeout_s = stop_timeout_s
        self.out = out
        self.procs: dict[str, subprocess.Popen] = {}
        self._readers: list[threading.Thread] = []
        self._teardown_hung: set[str] = set()
        self._lock = threading.Lock()
        self._stopping = False
        self._signalled = threading.Event()

    def log(self, text: str) -> None:
        with self._lock:
            print(f"[launch] {text}", file=self.out, flush=True)

    def _pump(self, name: str, stream) -> None:
        for raw in iter(stream.readline, b""):
            line = raw.decode(errors="replace").rstrip("\n")
            with self._lock:
                print(f"[{name}] {line}", file=self.out, flush=True)
        stream.close()

    def start(self) -> None:
        commands = [[str(find_executable(s.package, s.executable)), *ros_args(s)] for s in self.specs]
        for spec, cmd in zip(self.specs, commands):
            proc = subprocess.Popen(cmd, env=self.env, stdin=subprocess.DEVNULL,
                                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                    preexec_fn=_die_with_parent)
            self.procs[spec.name] = proc
            self.log(f"started {spec.name} (pid {proc.pid}): {spec.package}/{spec.executable}")
            reader = threading.Thread(target=self._pump, args=(spec.name, proc.stdout), daemon=True)
            reader.start()
            self._readers.append(reader)

    def _status(self, name: str, proc) -> int:
        """A node's exit status; one ended by its own teardown watchdog (runtime.TEARDOWN_SIGNAL:
        its work done and closed, only rcl's teardown hung) counts as a clean exit, said once."""
        if proc.returncode == -TEARDOWN_SIGNAL:
            if name not in self._teardown_hung:
                self._teardown_hung.add(name)
                self.log(f"{name}: rcl teardown hung after the node closed; ended by its watchdog")
            return 0
        return proc.returncode

    def request_stop(self, *_args) -> None:
        self._signalled.set()

    def wait(self) -> int:
        """Block until the launch ends; return its exit status (0 clean, 1 a node crashed)."""
        required = {s.name for s in self.specs if s.required}
        status = 0
        while True:
            if self._signalled.is_set():
                self.log("stop requested")
                break
            finished = {n: self._status(n, p) for n, p in self.procs.items() if p.poll() is not None}
            crashed = {n: c for n, c in finished.items() if c != 0}
            if crashed:
                for name, code in crashed.items():
                    how = f"signal {signal.Signals(-code).name}" if code < 0 else f"exit code {code}"
                    self.log(f"node {name} crashed ({how})")
                status = 1
                break
            if required & finished.keys():
                self.log(f"{', '.join(sorted(required & finished.keys()))} finished")
                break
            if finished.keys() == self.procs.keys():
                break
            time.sleep(0.05)
        stop_status = self.stop()
        return status or stop_status

    def stop(self) -> int:
        """SIGINT every live node, then SIGTERM, then SIGKILL after the timeout.
        Returns 1 when a node had to be killed or failed while stopping."""
        self._stopping = True
        live = {n: p for n, p in self.procs.items() if p.poll() is None}
        for proc in live.values():
            proc.send_signal(signal.SIGINT)
        status = 0
        deadline = time.monotonic() + self.stop_timeout_s
        for escalate in (signal.SIGTERM, signal.SIGKILL):
            for name, proc in live.items():
                try:
                    proc.wait(timeout=max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    self.log(f"{name} did not stop in time: {escalate.name}")
                    if escalate == signal.SIGTERM:   # first its Python stacks, to show where
                        proc.send_signal(signal.SIGUSR1)
                        time.sleep(0.2)
                    proc.send_signal(escalate)
                    status = 1
            deadline = time.monotonic() + 2.0
        for name, proc in live.items():
            proc.wait()
            if self._status(name, proc) not in (0, -signal.SIGINT) and status == 0:
                self.log(f"node {name} exited with {proc.returncode} while stopping")
                status = 1
        for reader in self._readers:
            reader.join(timeout=1.0)
        return status

    def run(self) -> int:
        signal.signal(signal.SIGINT, self.request_stop)
        signal.signal(signal.SIGTERM, self.request_stop)
        faulthandler.register(signal.SIGUSR1, all_threads=True)   # where a hung launch waits, as the nodes'
        try:
            self.start()
        except LookupError as err:
            self.log(f"error: {err}")
            self.stop()
            return 2
        return self.wait()


def run_in_process(specs: list[NodeSpec], domain_id: Optional[int] = None) -> int:
    """All nodes in this process, each on an executor of its own (for debugging and tests)."""
    import importlib

    from rclpy.parameter import Parameter

    from uav_crowd_common.runtime import run_nodes

    env = launch_environment(domain_id)
    os.environ.update({k: env[k] for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_DOMAIN_ID")})

    def factory(spec: NodeSpec):
        if not spec.node_class:
            raise ValueError(f"{spec.name}: no node_class for the in-process mode")
        module, cls = spec.node_class.split(":")
        node_cls = getattr(importlib.import_module(module), cls)
        overrides = [Parameter(k, value=v) for k, v in spec.parameters.items()]
        return lambda: node_cls(node_name=spec.name, parameter_overrides=overrides)

    return run_nodes([factory(s) for s in specs], executor_per_node=True)


def main(argv: Optional[list[str]] = None) -> int:
    from uav_crowd_bringup.containers import AUTO_PROCESSES, agents_per_process, contain, parse_agents_per_process
    from uav_crowd_bringup.system import add_system_arguments

    parser = argparse.ArgumentParser(prog="launch", description=__doc__.splitlines()[0],
                                     epilog="Node parameters: docs/parameters.md or "
                                     "`<executable> --help`; precedence and waits: docs/running.md.")
    parser.add_argument("--domain-id", type=int, default=None,
                        help="ROS_DOMAIN_ID for every node (default: $ROS_DOMAIN_ID or one of its own)")
    parser.add_argument("--in-process", action="store_true",
                        help="run every node in this process (an executor and thread each)")
    parser.add_argument("--stop-timeout", type=float, default=DEFAULT_STOP_TIMEOUT_S,
                        help="seconds a node gets to stop before it is killed")
    parser.add_argument("--agents-per-process", type=parse_agents_per_process, default=None,
                        metavar="K|auto", help="agent nodes per process (one executor each); "
                        f"auto: 1 up to {AUTO_PROCESSES} UAVs, else about {AUTO_PROCESSES} processes")
    add_system_arguments(parser)
    args = parser.parse_args(argv)
    prepared = prepare(args)
    if isinstance(prepared, int):
        return prepared
    specs, env = prepared
    if args.in_process:
        os.environ.update(env)
        return run_in_process(specs, args.domain_id)
    specs = contain(specs, agents_per_process(args.uavs, args.agents_per_process))
    return Launcher(specs, env, args.stop_timeout).run()


def prepare(args, prog: str = "launch"):
    """(specs, environment) of a checked launch, its announcement printed; or the exit code 2
    after one line per problem, nothing started."""
    from uav_crowd_bringup.checks import plan_launch, print_problems
    from uav_crowd_bringup.system import system_environment

    specs, problems = plan_launch(args)
    if problems:
        return print_problems(problems, prog)
    env = launch_environment(args.domain_id)
    print(f"[launch] {join_line(env)}", flush=True)
    if args.episodes == 0:
        print("[launch] --episodes 0: a discovery check only (the world ends once every peer "
              "is seen)", flush=True)
    elsewhere = [g for g in ("orchestrator", "agents") if g not in args.nodes.split(",")]
    world = next((s for s in specs if s.package == "sim_world"), None)
    if world and elsewhere:
        wait = world.parameters.get("discovery_timeout_s", 20.0)
        print(f"[launch] the world waits {wait:g} s (discovery_timeout_s) for the "
              f"{', '.join(elsewhere)} started elsewhere; a longer wait: --param "
              f"world:discovery_timeout_s=S (docs/running.md)", flush=True)
    if args.record:
        if os.path.exists(args.record):   # plan_launch refused it unless --force
            print(f"[launch] --force: replacing {args.record}", flush=True)
            os.remove(args.record)
        Path(args.record).parent.mkdir(parents=True, exist_ok=True)
    if args.debug:
        env["UAV_CROWD_DEBUG"] = "1"
    return specs, system_environment(env, args)


if __name__ == "__main__":
    sys.exit(main())

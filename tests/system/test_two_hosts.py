"""Two hosts: the edge (world, orchestrator, planner) on one, the fleet in agent containers on
the other, as docs/running.md's split deployment. The hosts are two network namespaces this
test makes itself, joined by a veth pair on a private /24 that exists only between them
(nothing leaves the machine); DDS runs over UDP only (no shared memory across the "hosts"),
signed, and the episodes equal the in-process runner's."""
from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from launched import LAPSES, PATIENT, TICK_WAIT, Launched
from test_parity import EPISODES
from edge_orchestrator.conversions import metrics_from_msg
from sim_world.core.scenario_io import resolve_scenarios
from sim_world.recording.replay import iter_messages
from uav_crowd_bringup.keystore_cli import create_system_keystore
from uav_crowd_common import names
from uav_crowd_eval.runner import run_batch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
import netns  # noqa: E402

N_UAVS, SEED = 4, 5


@pytest.fixture
def two_hosts():
    """[(namespace, address)] of two hosts on one link (tools/netns.py): each has its loopback,
    the veth end and a multicast route to it (DDS's discovery), and no other interface or route."""
    hosts = netns.make_hosts(f"c{os.getpid() % 10000}", f"10.213.{os.getpid() % 250}")
    try:
        yield [(ns, address) for ns, address, _ in hosts]
    finally:
        netns.drop_hosts(hosts)


def _processes(ns: str) -> str:
    """What still runs on a host, each process's state and command line, after asking every
    Python one for its threads' stacks (SIGUSR1: the nodes' and the launcher's faulthandler;
    they come out in the launch's output): what a hung launch was waiting on."""
    pids = subprocess.run(["ip", "netns", "pids", ns], capture_output=True, text=True, timeout=30).stdout.split()
    rows = []
    for pid in map(int, pids):
        try:
            with open(f"/proc/{pid}/stat") as f:
                state = f.read().rsplit(")", 1)[1].split()[0]
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                cmd = f.read().replace(b"\0", b" ").decode(errors="replace")[:160]
            if "python" in cmd:
                os.kill(pid, signal.SIGUSR1)
        except (FileNotFoundError, ProcessLookupError):
            continue
        rows.append(f"  {pid} {state} {cmd}")
    time.sleep(1.0)
    return "\n".join(rows) or "  (none)"


def _around(edge: Launched, fleet: Launched, words) -> str:
    """The lines of either host that hold one of `words`, and the edge's last 40."""
    said = [f"{host}: {line}" for host, run in (("edge", edge), ("fleet", fleet)) for line in run.lines
            if any(w in line for w in words)]
    return "\n".join(said[:40]) + "\n--- the edge's last lines:\n" + "\n".join(edge.lines[-40:])


def _on_host(ns: str, peer: str, args: list) -> Launched:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET", ROS_STATIC_PEERS=peer,
               FASTDDS_BUILTIN_TRANSPORTS="UDPv4")
    return Launched(["ip", "netns", "exec", ns, sys.executable, "-m", "uav_crowd_bringup.launcher", *args], env)


@pytest.mark.slow
def test_the_fleet_on_another_host_flies_the_runners_episodes(tmp_path, two_hosts):
    from conftest import TEST_DOMAIN_ID

    (edge_ns, edge_ip), (fleet_ns, fleet_ip) = two_hosts
    keystore = str(tmp_path / "keystore")
    create_system_keystore(keystore, N_UAVS)
    common = ["--uavs", str(N_UAVS), "--seed", str(SEED), "--domain-id", str(TEST_DOMAIN_ID),
              "--keystore", keystore]
    bag = tmp_path / "edge.mcap"
    fleet = _on_host(fleet_ns, edge_ip, ["--nodes", "agents", "--agents-per-process", "2", *common, *PATIENT])
    edge = _on_host(edge_ns, fleet_ip,
                    ["--nodes", "world,orchestrator,planner", "--episodes", str(EPISODES), "--no-viz",
                     "--record", str(bag), "--param", "world:discovery_timeout_s=120", *common, *TICK_WAIT])
    try:
        t0 = time.monotonic()
        try:   # not Launched.until: it returns once the output has ended, maybe before the exit
            edge.proc.wait(timeout=300)
        except subprocess.TimeoutExpired:
            left = _processes(edge_ns)
            text = edge.text()
            ended = next((i for i, line in enumerate(text.splitlines()) if "[launch] world finished" in line), None)
            pytest.fail(f"the edge did not finish in {time.monotonic() - t0:.0f} s; still on its host:\n{left}\n"
                        f"its warnings: {[line for line in text.splitlines() if 'WARN' in line or 'ERROR' in line][:20]}\n"
                        f"(world finished at line {ended} of {len(text.splitlines())})\n" + text[-8000:]
                        + "\n--- fleet:\n" + fleet.text()[-3000:])
        edge.until(lambda: not edge._reader.is_alive(), 5.0)   # its last lines read
        assert edge.proc.returncode == 0, edge.text()[-4000:] + "\n--- fleet:\n" + fleet.text()[-3000:]
    finally:
        edge.stop()
        fleet.stop()
    # the agents' statuses and actions reached the edge over the link, and its ticks the fleet
    assert netns.received_bytes(edge_ns) > 100_000 and netns.received_bytes(fleet_ns) > 100_000
    started = fleet.find(r"\[launch\] started (\S+) \(pid \d+\): uav_agent/(\w+)")
    assert [m.groups() for m in started] == [("uav_0-uav_1", "agents"), ("uav_2-uav_3", "agents")]
    for lapse in LAPSES:   # each with the lines around it (what was waited for, by whom)
        assert not edge.find(lapse) and not fleet.find(lapse), _around(edge, fleet, (*LAPSES, "no answer", "WARN"))
    assert not edge.find(r"refused \("), edge.text()[-3000:]   # every message verified
    ours = [metrics_from_msg(msg) for _t, _type, msg, _ in iter_messages(str(bag), [names.ORCH_METRICS])]
    source = resolve_scenarios(None, n_uavs=N_UAVS)[0]
    batch = [r.metrics for r in run_batch(source, SEED, range(EPISODES), "proposed")]
    assert len(ours) == EPISODES
    for k, (got, ref) in enumerate(zip(ours, batch)):
        assert got == ref, f"episode {k}: two hosts {got} != runner {ref}"

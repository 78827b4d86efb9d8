"""Two hosts on one machine: network namespaces joined by a veth pair (needs root, iproute2).

Each host has its loopback, its end of the veth and a multicast route to it (DDS discovery),
and no other interface or route, so whatever one host's processes say to the other crosses
the veth. Used by tests/system/test_two_hosts.py and benchmarks/container_demo.py.
"""
from __future__ import annotations

import json
import subprocess


def _ip(*args: str) -> None:
    done = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=30)
    if done.returncode != 0:
        raise RuntimeError(f"ip {' '.join(args)}: {done.stderr.strip()} (the hosts are made as root)")


def make_hosts(tag: str, subnet: str) -> list:
    """[(namespace, address, veth end)] of two hosts on subnet (e.g. "10.213.7"), named by tag;
    any left by an earlier run of the same tag are removed first. On an error the hosts made
    so far are removed and the error raised."""
    hosts = [(f"uav{tag}{side}", f"{subnet}.{k}", f"uv{tag}{side}") for k, side in ((1, "a"), (2, "b"))]
    drop_hosts(hosts)
    try:
        for ns, _, _ in hosts:
            _ip("netns", "add", ns)
        _ip("link", "add", hosts[0][2], "type", "veth", "peer", "name", hosts[1][2])
        for ns, address, dev in hosts:
            _ip("link", "set", dev, "netns", ns)
            _ip("-n", ns, "addr", "add", f"{address}/24", "dev", dev)
            _ip("-n", ns, "link", "set", "lo", "up")
            _ip("-n", ns, "link", "set", dev, "up")
            _ip("-n", ns, "route", "add", "224.0.0.0/4", "dev", dev)   # DDS discovery's multicast
    except Exception:
        drop_hosts(hosts)
        raise
    return hosts


def drop_hosts(hosts) -> None:
    """Remove the hosts' namespaces (the veth pair goes with them) and an end never moved."""
    for ns, _, dev in hosts:
        subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=30)
        subprocess.run(["ip", "link", "del", dev], capture_output=True, timeout=30)


def received_bytes(ns: str) -> int:
    """Bytes the namespace's veth end has received (the only way in from the other host)."""
    out = subprocess.run(["ip", "-n", ns, "-s", "-j", "link", "show", "type", "veth"], check=True,
                         capture_output=True, text=True, timeout=30).stdout
    return sum(link["stats64"]["rx"]["bytes"] for link in json.loads(out))

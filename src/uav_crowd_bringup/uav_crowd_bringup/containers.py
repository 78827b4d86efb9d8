"""Agent containers: K agent nodes in one process (uav_agent's `agents` executable).

A process per UAV costs a Python interpreter with its imports and a DDS participant each: at
N = 50 that start took 54 s on 2 cores, and every participant discovers every other one.
`--agents-per-process K` groups the agents K to a process instead; each keeps its own node
name, parameters and credentials, so the lockstep protocol and the outcomes do not change.
"""
from __future__ import annotations

import argparse
import math
from typing import Optional

from uav_crowd_bringup.launcher import NodeSpec

# `auto`: one process per UAV up to this many (the layout every parity test runs), and above
# it about this many agent processes, however large the fleet (2 cores: more processes only
# add start-up and discovery, not throughput).
AUTO_PROCESSES = 10
CONTAINER_EXECUTABLE = "agents"


def agents_per_process(n_uavs: int, requested: Optional[int]) -> int:
    """K for a fleet of n_uavs: `requested`, or with None (auto) 1 up to AUTO_PROCESSES UAVs
    and ceil(n_uavs / AUTO_PROCESSES) above."""
    if requested is not None:
        return requested
    return 1 if n_uavs <= AUTO_PROCESSES else math.ceil(n_uavs / AUTO_PROCESSES)


def contain(specs: list[NodeSpec], k: int) -> list[NodeSpec]:
    """The launch's specs with its agent nodes grouped k to a container (k = 1: unchanged).
    A container is named after its first and last agent: uav_0-uav_9."""
    agents = [s for s in specs if s.package == "uav_agent" and s.executable == "agent"]
    if k <= 1 or not agents:
        return specs
    rest = [s for s in specs if s not in agents]
    containers = []
    for i in range(0, len(agents), k):
        members = agents[i:i + k]
        name = members[0].name if len(members) == 1 else f"{members[0].name}-{members[-1].name}"
        containers.append(NodeSpec("uav_agent", CONTAINER_EXECUTABLE, name, members=members))
    return rest + containers


def parse_agents_per_process(text: str) -> Optional[int]:
    """argparse type of --agents-per-process: a count >= 1, or `auto` (None)."""
    if text == "auto":
        return None
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected a count >= 1 or auto, got {text!r}")
    return int(text)

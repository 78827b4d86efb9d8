"""Several UAV agent nodes in one process, on one executor (ROS 2 composition).

Each agent is still its own rclpy node (uav_agent.node.AgentNode) with its own name,
parameters and credentials; what they share is the process, its DDS participant (one per
context: a fleet of 200 agents in 10 containers is 10 participants for discovery, not 200),
one interpreter with its imports, one executor thread, and one reader each of /world/tick and
/orchestrator/assignments (uav_agent.fleet_reader). The command line holds one `--ros-args ... --`
group per agent, each exactly what `agent` alone would get:

    agents --ros-args -r __node:=uav_0 -p uav_index:=0 ... -- --ros-args -r __node:=uav_1 ... --

The launcher builds these (`--agents-per-process K`, uav_crowd_bringup.launcher.ros_args;
docs/running.md). An argument before the first group (`--debug`, `--help`) is the
container's own.
"""
from __future__ import annotations

import sys
from typing import Optional

from uav_crowd_common.runtime import run_nodes

ROS_ARGS, END = "--ros-args", "--"


def node_groups(argv: list[str]) -> tuple[list[str], list[list[str]]]:
    """(the container's own arguments, one `--ros-args ... --` list per agent node).
    A group's closing `--` may be left out on the last one."""
    own: list[str] = []
    groups: list[list[str]] = []
    current: Optional[list[str]] = None
    for arg in argv:
        if current is None:
            if arg == ROS_ARGS:
                current = [arg]
            else:
                own.append(arg)
        elif arg == END:
            groups.append(current)
            current = None
        elif arg == ROS_ARGS:
            raise ValueError("a --ros-args group must end with -- before the next one")
        else:
            current.append(arg)
    if current is not None:
        groups.append(current)
    return own, groups


def agent_factory(ros_args: list[str], fleet=None):
    """An AgentNode made from its own arguments only (not the process's), reading the
    fleet-wide messages through `fleet` (uav_agent.fleet_reader.FleetReader) if given."""
    def make():
        from uav_agent.node import AgentNode

        return AgentNode(cli_args=ros_args, use_global_arguments=False, fleet=fleet)
    return make


def main(args: Optional[list[str]] = None) -> None:
    from uav_agent.node import AgentNode

    argv = list(sys.argv if args is None else args)
    try:
        own, groups = node_groups(argv)
    except ValueError as err:
        print(f"agents: error: {err}", file=sys.stderr, flush=True)
        sys.exit(2)
    if "-h" in own[1:] or "--help" in own[1:]:
        sys.exit(run_nodes([AgentNode], args=own))
    if not groups:
        print("agents: error: no agent: give one --ros-args ... -- group per agent node",
              file=sys.stderr, flush=True)
        sys.exit(2)
    from uav_agent.fleet_reader import FleetReader

    fleet = FleetReader()   # one executor: its agents share one reader per fleet-wide topic
    sys.exit(run_nodes([agent_factory(g, fleet) for g in groups], args=own))

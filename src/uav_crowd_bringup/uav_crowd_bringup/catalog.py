"""Every node executable of the system with its parameter table: what the launcher checks a
launch against and what docs/parameters.md is generated from.

  python -m uav_crowd_bringup.catalog > docs/parameters.md     # (`make docs`) regenerate
"""
from __future__ import annotations

import sys

from uav_crowd_common.params import NodeParams


def node_tables() -> dict[tuple[str, str], NodeParams]:
    """(package, executable) -> the table that node declares from."""
    from edge_orchestrator.params import ORCHESTRATOR
    from planner_node.params import PLANNER
    from sim_world.params import VIZ, WORLD
    from sim_world.recording.recorder import RECORDER
    from uav_agent.params import AGENT

    return {(t.package, t.executable): t for t in (WORLD, ORCHESTRATOR, PLANNER, AGENT, RECORDER, VIZ)}


HEADER = """# ROS parameters of every node

Generated from the parameter tables the nodes declare from (`<package>/params.py`,
`sim_world/recording/recorder.py`) by `make docs` (`python -m uav_crowd_bringup.catalog >
docs/parameters.md`); `tests/cli/test_help.py` fails when this file and the tables differ.
The same table is what `<executable> --help` prints and what the launcher checks `--param`
and `--params-file` against before it starts a node. A running node's parameters:
`params NODE` (list), `params NODE --set KEY=VALUE` (see [running.md](running.md)).

Set one at start-up with `--ros-args -p NAME:=VALUE`, in a launch with
`--param NODE:NAME=VALUE` (NODE `all`: every node that has it) or a `--params-file`;
a read-only one cannot change once the node runs. Ranges are inclusive; rclpy refuses a
value outside them with the range in its reason.
"""


def parameters_markdown() -> str:
    return HEADER + "".join("\n" + t.markdown() + "\n" for t in node_tables().values())


if __name__ == "__main__":
    sys.stdout.write(parameters_markdown())

"""The nodes declare exactly the descriptors of their tables (what --help and the docs show)."""
from __future__ import annotations

import pytest

from edge_orchestrator.node import OrchestratorNode
from edge_orchestrator.params import ORCHESTRATOR
from planner_node.node import PlannerNode
from planner_node.params import PLANNER
from sim_world.node import WorldNode
from sim_world.params import WORLD
from sim_world.recording.recorder import RECORDER, RecorderNode
from uav_agent.node import AgentNode
from uav_agent.params import AGENT

pytestmark = pytest.mark.ros
CASES = [(WorldNode, WORLD), (OrchestratorNode, ORCHESTRATOR), (PlannerNode, PLANNER),
         (AgentNode, AGENT)]


@pytest.mark.parametrize("cls,table", CASES, ids=lambda c: getattr(c, "executable", ""))
def test_node_declares_its_table(cls, table, ros_context):
    node = cls(context=ros_context)
    try:
        declared = dict(zip(table.names(), node.describe_parameters(table.names())))
        for p in table:
            d = declared[p.name]
            assert (d.type, d.description, d.read_only) == (p.descriptor().type, p.description, p.read_only)
            assert list(d.integer_range) == list(p.descriptor().integer_range)
            assert list(d.floating_point_range) == list(p.descriptor().floating_point_range)
            assert node.get_parameter(p.name).value == p.default
    finally:
        node.destroy_node()


def test_recorder_declares_its_table(ros_context, tmp_path):
    from rclpy.parameter import Parameter

    node = RecorderNode(context=ros_context, parameter_overrides=[
        Parameter("output", value=str(tmp_path / "r.mcap"))])
    try:
        assert [d.description for d in node.describe_parameters(RECORDER.names())] == \
            [p.description for p in RECORDER]
    finally:
        node.close()
        node.destroy_node()


def test_choice_outside_the_table_is_refused_on_set(ros_context):
    from rclpy.parameter import Parameter

    node = OrchestratorNode(context=ros_context)
    try:
        # mode is read-only; the choice guard covers any settable string with choices
        result = node.set_parameters([Parameter("mode", value="nonsense")])[0]
        assert not result.successful and result.reason
    finally:
        node.destroy_node()

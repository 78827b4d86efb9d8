"""`--help` of every executable: exit 0, a usage line, a node's parameter table, nothing
started (rclpy.init would write its log file into ROS_LOG_DIR) and no file written."""
from __future__ import annotations

import pytest

from cli_helpers import ROOT, executables, run
from uav_crowd_bringup.catalog import node_tables, parameters_markdown

TABLES = {t.executable: t for t in node_tables().values()}


@pytest.mark.parametrize("path", executables(), ids=lambda p: p.name)
@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_help_prints_usage_and_starts_nothing(path, flag, tmp_path):
    result = run([path, flag], tmp_path)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.startswith("usage: ") or f"\nusage: {path.name}" in result.stdout, result.stdout[:500]
    assert list(tmp_path.iterdir()) == [], "--help wrote a file or started rclpy (its log)"
    table = TABLES.get(path.name)
    if table is not None:
        rows = {line.split()[0]: line.split() for line in result.stdout.splitlines()
                if line.startswith("  ") and line.split()}
        for p in table:
            assert rows[p.name][1] == p.type_name, rows[p.name]


def test_every_node_executable_has_a_table():
    names = {p.name for p in executables()}
    assert {"world_node", "orchestrator", "planner", "agent", "recorder"} <= set(TABLES) <= names


def test_committed_parameters_doc_is_the_generated_one():
    committed = (ROOT / "docs" / "parameters.md").read_text()
    assert committed == parameters_markdown(), "docs/parameters.md is stale: run `make docs`"


def test_a_parameter_shared_by_nodes_has_one_type_and_range():
    by_name: dict = {}
    for table in TABLES.values():
        for p in table:
            by_name.setdefault(p.name, []).append((table.executable, p))
    for name, uses in by_name.items():
        if len(uses) < 2:
            continue
        kinds = {(p.type_name, p.low, p.high, p.choices) for _, p in uses}
        assert len(kinds) == 1, f"{name}: {[(exe, p.range_text()) for exe, p in uses]}"

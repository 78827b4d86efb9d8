"""`params` lists, reads and sets a running node's parameters through its parameter services."""
from __future__ import annotations

import os
import signal
import subprocess

import pytest

from cli_helpers import exe, one_error_line, run

pytestmark = [pytest.mark.ros, pytest.mark.slow]
PARAMS = exe("uav_crowd_bringup", "params")


@pytest.fixture
def planner(tmp_path):
    proc = subprocess.Popen([str(exe("planner_node", "planner"))], cwd=tmp_path, env=dict(os.environ),
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    yield proc
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def test_list_get_set_and_refusal(planner, tmp_path):
    listed = run([PARAMS, "planner", "--timeout", "20"], tmp_path)
    assert listed.returncode == 0, listed.stderr
    row = next(l for l in listed.stdout.splitlines() if l.startswith("max_time_budget_s"))
    assert row.split()[1:3] == ["double", "2.0"] and "upper bound" in row

    done = run([PARAMS, "planner", "--set", "max_time_budget_s=4.5"], tmp_path)
    assert done.returncode == 0 and "max_time_budget_s = 4.5" in done.stdout, done.stderr
    assert run([PARAMS, "planner", "--get", "max_time_budget_s"], tmp_path).stdout.strip() == "4.5"

    refused = run([PARAMS, "planner", "--set", "max_time_budget_s=999"], tmp_path)
    line = one_error_line(refused, "params")
    assert "refused max_time_budget_s=999" in line and "Max: 60.0" in line
    assert run([PARAMS, "planner", "--get", "max_time_budget_s"], tmp_path).stdout.strip() == "4.5"

    typo = one_error_line(run([PARAMS, "planner", "--set", "max_budget=1"], tmp_path), "params")
    assert "no parameter 'max_budget'" in typo
    nodes = run([PARAMS, "--timeout", "10"], tmp_path)
    assert "planner" in nodes.stdout.split()


def test_unknown_node_is_one_line(tmp_path):
    line = one_error_line(run([PARAMS, "no_such_node", "--timeout", "1"], tmp_path), "params")
    assert "no node 'no_such_node' answered within 1 s" in line

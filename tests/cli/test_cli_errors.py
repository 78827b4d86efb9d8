"""A bad file or a bad value in any CLI: one line on stderr naming it, exit code 2, no
traceback (that is behind --debug); nothing it should keep is replaced."""
from __future__ import annotations

import pytest

from cli_helpers import exe, module, one_error_line, run


@pytest.fixture
def bad(tmp_path):
    files = {"mcap": b"not an mcap file\n", "yaml": b"grid_size: [\n", "jsonl": b"garbage\n",
             "pt": b"not a checkpoint\n"}
    out = {}
    for suffix, data in files.items():
        out[suffix] = tmp_path / f"bad.{suffix}"
        out[suffix].write_bytes(data)
    (tmp_path / "bad.json").write_text("{}")   # the checkpoint's metadata beside bad.pt
    return out


def test_evaluate_bad_checkpoint(bad, tmp_path):
    line = one_error_line(run([exe("uav_agent", "evaluate"), "--policy", bad["pt"], "--maps", "1"], tmp_path), "evaluate")
    assert "obs_dim" in line or "bad.pt" in line


def test_evaluate_missing_checkpoint_npz_names_it(tmp_path):
    line = one_error_line(run([exe("uav_agent", "evaluate"), "--policy", tmp_path / "run.npz"], tmp_path), "evaluate")
    assert "run" in line and "checkpoint" in line


def test_evaluate_bad_scenario(bad, tmp_path):
    line = one_error_line(run([exe("uav_agent", "evaluate"), "--scenario", bad["yaml"], "--maps", "1"], tmp_path), "evaluate")
    assert "bad.yaml:2: invalid YAML" in line


def test_train_bad_scenario(bad, tmp_path):
    line = one_error_line(run([exe("uav_agent", "train"), "--scenario", bad["yaml"], "--steps", "8"], tmp_path), "train")
    assert "bad.yaml" in line


def test_train_keeps_an_existing_checkpoint(tmp_path):
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "dqn8.pt").write_bytes(b"precious")
    line = one_error_line(run([exe("uav_agent", "train"), "--out", "runs", "--steps", "8"], tmp_path), "train")
    assert "dqn8.pt" in line and "--force" in line
    assert (tmp_path / "runs" / "dqn8.pt").read_bytes() == b"precious"


@pytest.mark.parametrize("name", ["bag_summary", "bag_replay"])
def test_bag_tools_on_a_non_mcap_file(name, bad, tmp_path):
    line = one_error_line(run([exe("sim_world", name), bad["mcap"]], tmp_path), name)
    assert "not a valid MCAP file" in line


def test_bag_summary_missing_file(tmp_path):
    line = one_error_line(run([exe("sim_world", "bag_summary"), tmp_path / "nope.mcap"], tmp_path), "bag_summary")
    assert "nope.mcap: No such file or directory" in line


def test_ledger_verify_on_a_non_ledger(bad, tmp_path):
    line = one_error_line(run([exe("edge_orchestrator", "ledger_verify"), bad["jsonl"]], tmp_path), "ledger_verify")
    assert "not a reliability ledger" in line


def test_paper_bad_scenario_and_kept_results(bad, tmp_path):
    one_error_line(run([exe("uav_crowd_eval", "paper"), "--scenario", bad["yaml"], "--out", "o"], tmp_path), "paper")
    (tmp_path / "kept").mkdir()
    (tmp_path / "kept" / "RESULTS.md").write_text("full run")
    line = one_error_line(run([exe("uav_crowd_eval", "paper"), "--quick", "--out", "kept"], tmp_path), "paper")
    assert "--force" in line and (tmp_path / "kept" / "RESULTS.md").read_text() == "full run"


def test_paper_quick_writes_its_own_folder():
    from uav_crowd_eval.cli import parse_args

    assert parse_args(["--quick"]).out == "results-quick" and parse_args([]).out == "results"


@pytest.mark.ros
@pytest.mark.parametrize("name,package,args,expected", [
    ("world_node", "sim_world", ["-p", "scenario:=/nonexistent/s.yaml"], "/nonexistent/s.yaml"),
    ("planner", "planner_node", ["--params-file", "/nonexistent/p.yaml"], "no such parameters file"),
    ("agent", "uav_agent", ["-p", "n_uavs:=0"], "n_uavs"),
    ("orchestrator", "edge_orchestrator", ["-p", "tick_timeout_s:=-5.0"], "tick_timeout_s"),
])
def test_node_user_error_is_one_line(name, package, args, expected, tmp_path):
    line = one_error_line(run([exe(package, name), "--ros-args", *args], tmp_path), name)
    assert expected in line


@pytest.mark.ros
def test_world_keeps_an_existing_recording(tmp_path):
    bag = tmp_path / "run.mcap"
    bag.write_bytes(b"precious")
    line = one_error_line(run([exe("sim_world", "world_node"), "--ros-args", "-p", f"record:={bag}"], tmp_path), "world_node")
    assert "exists: not replaced" in line and bag.read_bytes() == b"precious"


def test_debug_shows_the_traceback(bad, tmp_path):
    result = run([exe("sim_world", "bag_summary"), "--debug", bad["mcap"]], tmp_path)
    assert result.returncode != 0 and "Traceback" in result.stderr


def test_launcher_refusal_from_the_command_line(tmp_path):
    result = run([*module("uav_crowd_bringup.launcher"), "--domain-id", "60", "--uavs", "0"], tmp_path)
    one_error_line(result, "launch")
    assert "[launch] started" not in result.stdout


def test_demo_refusal_from_the_command_line(tmp_path):
    result = run([*module("uav_crowd_bringup.demo"), "--domain-id", "60", "--uavs", "0"], tmp_path)
    assert "n_uavs=0" in one_error_line(result, "demo")
    assert list(tmp_path.iterdir()) == []   # no recordings/ folder made

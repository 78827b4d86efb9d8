"""The launcher refuses a bad launch before any node starts: one line a problem, exit 2."""
from __future__ import annotations

import argparse

import pytest

from uav_crowd_bringup import launcher
from uav_crowd_bringup.checks import plan_launch
from uav_crowd_bringup.system import add_system_arguments


@pytest.fixture
def refused(capsys, monkeypatch):
    """refused(*argv): the error lines of `launch ARGV`, which must exit 2 having started nothing."""
    started = []
    monkeypatch.setattr(launcher.Launcher, "start", lambda self: started.append(self))

    def run(*argv) -> list[str]:
        code = launcher.main(["--domain-id", "60", *argv])
        out, err = capsys.readouterr()
        assert code == 2 and not started and "[launch] started" not in out, (code, out, err)
        lines = err.splitlines()
        assert lines and all(l.startswith("launch: error: ") for l in lines), lines
        return lines
    return run


def _yaml(tmp_path, text: str) -> str:
    path = tmp_path / "params.yaml"
    path.write_text(text)
    return str(path)


CASES = {
    "unknown node": (["--param", "orchestr:gating=false"], "no node 'orchestr' in this launch (did you mean orchestrator?)"),
    "unknown key": (["--param", "orchestrator:nosuch_key=1"], "no parameter 'nosuch_key'"),
    "type": (["--param", "planner:max_time_budget_s=abc"], "must be a double, got a string"),
    "range, not type": (["--param", "world:tick_timeout_s=-5"], "tick_timeout_s=-5.0: must be in [0.001, 60.0]"),
    "choice": (["--param", "uav_0:policy=ppo9"], "policy=ppo9: must be one of: ppo8_local, ppo4_local"),
    "oracle under the default": (["--param", "uav_0:policy=ppo8_oracle"],
                                 "obs_mode: 'local' is asked for, but policy ppo8_oracle reads 'bfs_oracle'"),
    "local under the oracle": (["--method", "proposed_oracle_obs", "--param", "uav_1:policy=dqn8_local"],
                               "obs_mode: 'bfs_oracle' is asked for, but policy dqn8_local reads 'local'"),
    "no uavs": (["--uavs", "0"], "--uavs 0: n_uavs=0: must be in [1, 200]"),
    "too many uavs": (["--uavs", "201"], "--uavs 201: n_uavs=201: must be in [1, 200]"),
    "key owned by an option": (["--param", "all:seed=3"], "seed is set by --seed"),
    "unknown remap node": (["--remap", "wrld:/a=/b"], "--remap wrld:/a=/b: no node 'wrld'"),
    "unknown --nodes": (["--nodes", "world,foo"], "--nodes: unknown foo"),
    "not NODE:KEY=VALUE": (["--param", "gating=false"], "--param 'gating=false': expected NODE:KEY=VALUE"),
    "unknown method": (["--method", "nope"], "--method: method: must be one of"),
    "missing params file": (["--params-file", "/nonexistent/p.yaml"], "--params-file /nonexistent/p.yaml: no such file"),
    "missing scenario": (["--scenario", "/nonexistent/s.yaml"], "--scenario /nonexistent/s.yaml: no such file or folder"),
    "domain id": (["--domain-id", "300"], "--domain-id 300: must be in [0, 232]"),
}


@pytest.mark.parametrize("name", CASES)
def test_refused_with_one_line(name, refused):
    argv, expected = CASES[name]
    lines = refused(*argv)
    assert len(lines) == 1 and expected in lines[0], lines


def test_every_problem_is_its_own_line(refused):
    lines = refused("--param", "orchestr:gating=false", "--param", "world:tick_timeout_s=-5",
                    "--scenario", "/nonexistent/s.yaml")
    assert len(lines) == 3, lines


def test_params_file_conflicting_with_method_is_an_error(tmp_path, refused):
    path = _yaml(tmp_path, "orchestrator:\n  ros__parameters:\n    gating: false\n")
    (line,) = refused("--params-file", path, "--method", "proposed")
    assert "gating=false conflicts with true set by --method" in line


def test_params_file_problems(tmp_path, refused):
    path = _yaml(tmp_path, "/**:\n  ros__parameters:\n    tick_timeout_s: 5\n    bogus: 1\n"
                           "orchestrater:\n  ros__parameters: {gating: true}\n")
    lines = refused("--params-file", path)
    assert any("tick_timeout_s=5: must be a double, got an int (write 5.0)" in l for l in lines), lines
    assert any("no parameter 'bogus'" in l for l in lines), lines
    assert any("no node 'orchestrater'" in l for l in lines), lines
    assert len(lines) == 3, lines


def test_existing_recording_is_kept_without_force(tmp_path, refused):
    bag = tmp_path / "run.mcap"
    bag.write_bytes(b"precious")
    (line,) = refused("--record", str(bag))
    assert "exists; kept" in line and bag.read_bytes() == b"precious"


def test_split_launch_without_a_shared_secret_is_refused(monkeypatch, refused):
    monkeypatch.delenv("UAV_CROWD_SECRET", raising=False)
    monkeypatch.delenv("UAV_CROWD_SECRET_FILE", raising=False)
    (line,) = refused("--nodes", "world,orchestrator,planner")
    assert "UAV_CROWD_SECRET" in line


def _args(*argv):
    parser = argparse.ArgumentParser()
    parser.add_argument("--domain-id", type=int, default=60)
    add_system_arguments(parser)
    return parser.parse_args(list(argv))


def test_explicit_param_wins_over_method_and_is_typed_by_the_descriptor(tmp_path):
    path = _yaml(tmp_path, "world:\n  ros__parameters:\n    give_up_after_ticks: 5\n")   # not set by the launcher
    specs, problems = plan_launch(_args("--method", "proposed", "--param", "orchestrator:gating=false",
                                        "--param", "all:tick_timeout_s=3", "--params-file", path))
    assert problems == []
    by_name = {s.name: s for s in specs}
    assert by_name["orchestrator"].parameters["gating"] is False
    value = by_name["world"].parameters["tick_timeout_s"]
    assert value == 3.0 and type(value) is float   # -p tick_timeout_s:=3 would be an int


def test_params_file_agreeing_with_the_launcher_passes(tmp_path):
    path = _yaml(tmp_path, "/**:\n  ros__parameters:\n    seed: 4\n")
    assert plan_launch(_args("--seed", "4", "--params-file", path))[1] == []
    assert plan_launch(_args("--seed", "5", "--params-file", path))[1]


def test_force_replaces_the_recording_and_the_domain_comes_first(tmp_path, capsys):
    bag = tmp_path / "run.mcap"
    bag.write_bytes(b"old")
    prepared = launcher.prepare(_args("--record", str(bag), "--force", "--uavs", "2"))
    assert not isinstance(prepared, int) and not bag.exists()
    first = capsys.readouterr().out.splitlines()[0]
    assert first.startswith("[launch] ROS_DOMAIN_ID=60 ROS_AUTOMATIC_DISCOVERY_RANGE=")
    assert "source tools/env.sh 60" in first


def test_a_large_fleet_waits_longer_for_each_tick_unless_told():
    def waits(*argv):
        specs, problems = plan_launch(_args(*argv))
        assert problems == []
        return {s.name: (s.parameters.get("first_tick_timeout_s"), s.parameters.get("tick_timeout_s"))
                for s in specs if s.name in ("world", "orchestrator", "uav_0")}
    assert set(waits("--uavs", "100").values()) == {(None, None)}   # the nodes' defaults
    assert set(waits("--uavs", "200").values()) == {(20.0, 4.0)}
    told = waits("--uavs", "200", "--param", "all:tick_timeout_s=9")
    assert set(told.values()) == {(20.0, 9.0)}

"""Config validation, scenario sampling (BFS acceptance, resamples) and scenario files."""
import json

import numpy as np
import pytest

from sim_world.core.config import ConfigError, ScenarioConfig
from sim_world.core.distance import UNREACHABLE, distance_field
from sim_world.core.scenario import FixedMap, sample_episode
from sim_world.core.scenario_io import (ScenarioFileError, default_scenario, load_scenario,
                                        load_scenarios, save_scenario, DATA_DIR)


@pytest.mark.parametrize("field,value,range_text", [
    ("grid_size", 3, "[4, 64]"), ("grid_size", 65, "[4, 64]"), ("obstacle_density", 1.0, "[0.0, 1.0)"),
    ("obstacle_density", -0.1, "[0.0, 1.0)"), ("energy_budget", -1.0, "(0.0, inf]"), ("t_max", 0, "[1, "),
    ("unreliable_ratio", 1.5, "[0.0, 1.0]"), ("p_drop", -0.1, "[0.0, 1.0]"), ("n_uavs", 0, "[1, "),
    ("action_set", 6, "4 or 8"), ("collision_mode", "wall", "bounce"), ("start_mode", "x", "depot"),
    ("obstacle_count", 300, "[0, 255]"), ("unreliable_action_noise", 2.0, "[0.0, 1.0]"),
])
def test_bad_config_names_field_and_range(field, value, range_text):
    with pytest.raises(ConfigError) as e:
        ScenarioConfig(**{field: value})
    assert e.value.field == field and field in str(e.value) and range_text in str(e.value)


def test_more_uavs_than_free_cells_rejected():
    with pytest.raises(ValueError, match="n_uavs"):
        ScenarioConfig(grid_size=4, obstacle_count=10, n_uavs=6)


def test_nested_profile_error_names_path():
    with pytest.raises(ConfigError) as e:
        ScenarioConfig.from_dict({"profiles": {"public": {"rep_prior": [0.5, 1.5]}}})
    assert e.value.field == "profiles.public.rep_prior[1]"
    with pytest.raises(ConfigError, match="unknown field"):
        ScenarioConfig.from_dict({"grid_sise": 16})


def test_default_obstacle_count_is_38():
    assert ScenarioConfig().n_obstacles == 38
    spec = sample_episode(ScenarioConfig(), 0, 0)
    assert spec.grid.obstacles.sum() == 38 and spec.grid.size == 16
    assert sample_episode(ScenarioConfig(obstacle_density=0.25), 0, 0).grid.obstacles.sum() == 64


@pytest.mark.parametrize("cfg", [ScenarioConfig(), ScenarioConfig(grid_size=12, start_mode="random"),
                                 ScenarioConfig(grid_size=20, obstacle_density=0.25, region_radius=2.0,
                                                restricted_zones=2, action_set=4)])
def test_every_start_reaches_every_task_goal(cfg):
    for ep in range(10):
        s = sample_episode(cfg, 3, ep)
        free = ~s.grid.blocked()
        assert free[s.starts[:, 0], s.starts[:, 1]].all()
        assert len({tuple(c) for c in s.starts.tolist()}) == cfg.n_uavs
        for t in s.tasks:
            assert s.grid.region_mask()[t.goal] and 0 < t.urgency <= 1
            d = distance_field(free, t.goal, cfg.action_set)
            assert (d[s.starts[:, 0], s.starts[:, 1]] < UNREACHABLE).all()


def test_dense_maps_are_resampled_and_counted():
    cfg = ScenarioConfig(grid_size=8, obstacle_density=0.45, action_set=4, start_mode="random", n_uavs=4)
    specs = [sample_episode(cfg, 0, ep) for ep in range(15)]
    assert sum(s.resamples for s in specs) > 0
    with pytest.raises(RuntimeError, match="resamples"):
        sample_episode(cfg.replace(max_resamples=0, obstacle_density=0.6), 0, 0)


def test_same_seed_same_episode_different_seed_differs():
    a, b = sample_episode(ScenarioConfig(), 5, 2), sample_episode(ScenarioConfig(), 5, 2)
    assert np.array_equal(a.grid.obstacles, b.grid.obstacles) and a.tasks == b.tasks and a.uavs == b.uavs
    c = sample_episode(ScenarioConfig(), 6, 2)
    assert not np.array_equal(a.grid.obstacles, c.grid.obstacles)


def test_config_round_trip_yaml_and_json(tmp_path):
    cfg = ScenarioConfig(grid_size=20, unreliable_ratio=0.2, p_drop=0.1, depot=(1, 2), seed=4)
    for name in ("c.yaml", "c.json"):
        assert load_scenario(save_scenario(cfg, tmp_path / name)) == cfg
    assert ScenarioConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg


def test_fixed_map_round_trip_and_spec(tmp_path):
    fm = load_scenario(DATA_DIR / "fixed_example.yaml")
    assert isinstance(fm, FixedMap)
    back = load_scenario(save_scenario(fm, tmp_path / "f.json"))
    assert np.array_equal(back.grid.obstacles, fm.grid.obstacles) and back.tasks == fm.tasks
    assert back.uavs == fm.uavs and back.config == fm.config
    s1, s2 = sample_episode(fm, None, 3), sample_episode(back, None, 3)
    assert np.array_equal(s1.noise_u, s2.noise_u) and s1.unreliable.sum() == 1
    spec = sample_episode(ScenarioConfig(), 2, 0)
    again = load_scenario(save_scenario(spec, tmp_path / "s.yaml"))
    assert np.array_equal(again.grid.obstacles, spec.grid.obstacles) and again.tasks == spec.tasks


def test_default_scenario_and_folder():
    assert default_scenario() == ScenarioConfig()
    kinds = sorted(type(s).__name__ for s in load_scenarios(DATA_DIR))
    assert kinds == ["FixedMap", "ScenarioConfig"]


def test_malformed_yaml_names_file_and_line(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("kind: scenario\ngrid_size: 16\nn_uavs: [5\nt_max: 10\n")
    with pytest.raises(ScenarioFileError) as e:
        load_scenario(p)
    assert str(p) in str(e.value) and e.value.line is not None and e.value.line >= 3


def test_bad_field_in_file_names_file_line_and_field(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("kind: scenario\ngrid_size: 16\n\np_drop: 1.5\n")
    with pytest.raises(ScenarioFileError) as e:
        load_scenario(p)
    assert e.value.line == 4 and e.value.field == "p_drop" and f"{p}:4" in str(e.value)
    p.write_text("kind: fixed_map\ngrid_size: 8\nstarts: [[0, 0]]\ntasks:\n  - {goal: [9, 9]}\n")
    with pytest.raises(ScenarioFileError, match="tasks"):
        load_scenario(p)
    j = tmp_path / "bad.json"
    j.write_text('{"grid_size": 16,\n "t_max": }')
    with pytest.raises(ScenarioFileError) as e:
        load_scenario(j)
    assert e.value.line == 2


def test_fixed_map_unreachable_goal_rejected(tmp_path):
    p = tmp_path / "wall.yaml"
    p.write_text("kind: fixed_map\ngrid_size: 4\nobstacles: [[1,0],[1,1],[1,2],[1,3]]\n"
                 "starts: [[0, 0]]\ntasks:\n  - {goal: [3, 3]}\n")
    with pytest.raises(ScenarioFileError, match="unreachable"):
        load_scenario(p)

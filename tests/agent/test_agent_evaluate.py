"""The evaluate function and CLIs on a handful of maps."""
import json

import numpy as np
import pytest

from sim_world.core.config import ScenarioConfig
from sim_world.core.scenario import sample_episode
from uav_agent import evaluate_cli, train_cli
from uav_agent.core.evaluation import EVAL_SEED, evaluate_policy
from uav_agent.core.policy import load_policy


@pytest.mark.parametrize("name", ["ppo4_oracle", "dqn8_oracle"])
def test_shipped_policy_reaches_goal_on_an_empty_map(name):
    pol = load_policy(name)
    cfg = ScenarioConfig(grid_size=10, obstacle_density=0.0, n_uavs=1, action_set=pol.action_set)
    res = evaluate_policy(pol, specs=[sample_episode(cfg, EVAL_SEED, i) for i in range(4)])
    assert res["success"] == (1.0, 0.0)
    assert res["reach_ratio"][0] == pytest.approx(1.0)  # shortest path on an empty map
    assert res["coll"] == (0.0, 0.0)


def test_evaluate_returns_sane_metrics_on_held_out_maps():
    res = evaluate_policy(load_policy("dqn4_oracle"), ScenarioConfig(n_uavs=1), n_maps=8)
    assert res["episodes"] == 8
    assert 0.0 <= res["success"][0] <= 1.0 and res["success"][0] >= 0.75
    assert res["reach_ratio"][0] >= 1.0 and res["reach_steps"][0] >= 1.0
    assert 0.0 <= res["coll"][0] <= 1.0 and 0.0 < res["energy_left"][0] <= 1.0
    with pytest.raises(ValueError, match="seed"):
        evaluate_policy(load_policy("dqn4_oracle"), n_maps=2, seed=3)  # a training seed


def test_guided_evaluation_follows_planner_waypoints():
    res = evaluate_policy(load_policy("ppo8_oracle"), ScenarioConfig(n_uavs=1), n_maps=4, guidance="ASTAR")
    assert res["success"][0] == 1.0 and res["reach_ratio"][0] <= 1.5


def test_evaluate_cli_prints_json(capsys):
    assert evaluate_cli.main(["--policy", "ppo8_oracle", "--maps", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["episodes"] == 3 and len(out["success"]) == 2


def test_evaluate_cli_refuses_a_checkpoint_of_another_observation(capsys):
    assert evaluate_cli.main(["--policy", "ppo8_local", "--obs-mode", "local", "--obs-radius", "3",
                              "--maps", "2", "--json"]) == 0
    assert evaluate_cli.main(["--policy", "ppo8_local", "--obs-radius", "2", "--maps", "2"]) != 0
    err = capsys.readouterr().err
    assert "radius=3" in err and "radius=2" in err and "radius, obs_dim differ" in err
    assert evaluate_cli.main(["--policy", "ppo8_oracle", "--obs-mode", "local", "--maps", "2"]) != 0
    assert "mode=bfs_oracle" in capsys.readouterr().err


def test_train_cli_writes_checkpoint_csv_and_png(tmp_path):
    assert train_cli.main(["--algo", "ppo", "--action-set", "4", "--grid", "8", "--steps", "1024",
                           "--n-envs", "16", "--pool-size", "16", "--eval-maps", "2", "--quiet",
                           "--out", str(tmp_path), "--name", "tiny"]) == 0
    for suffix in (".pt", ".json", "_log.csv", "_curve.png"):
        assert (tmp_path / f"tiny{suffix}").stat().st_size > 0
    meta = json.loads((tmp_path / "tiny.json").read_text())
    assert meta["algo"] == "ppo" and meta["action_set"] == 4 and meta["grid_size"] == 8
    assert meta["obs_mode"] == "local"   # the paper's o_t unless --obs-mode says otherwise
    assert load_policy(tmp_path / "tiny.pt").act(np.zeros(156, np.float32)) in range(4)


def test_per_map_reduces_each_maps_uavs_and_keeps_an_all_nan_map_nan():
    import numpy as np

    from uav_agent.core.evaluation import per_map

    v = np.array([1.0, 0.0, np.nan, np.nan, 2.0, np.nan])   # 3 maps x 2 UAVs
    got = per_map(v, 2)
    assert got[0] == 0.5 and np.isnan(got[1]) and got[2] == 2.0
    assert per_map(v, 2, np.nansum)[0] == 1.0

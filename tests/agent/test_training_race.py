"""The training race's rules (benchmarks/race_rules.py) and the like-for-like reward: the
Gymnasium env SB3 trains on pays the same shaped reward as the project's trainer."""
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))

import race_rules as rules  # noqa: E402


def test_checks_fall_after_first_then_every_larger_of_first_and_a_share():
    s = rules.CheckSchedule(first=0.5, share=0.1)
    assert not s.due(0.49) and s.due(0.5)
    s.checked(0.6)
    assert not s.due(1.09) and s.due(1.1)          # 0.6 + max(0.5, 0.06)
    s.checked(20.0)
    assert not s.due(21.9) and s.due(22.0)         # 20 + max(0.5, 2.0)


def test_schedule_refuses_a_nonpositive_first_check():
    with pytest.raises(ValueError, match="first"):
        rules.CheckSchedule(first=0.0)


def test_a_run_stops_at_the_budget_or_at_full_success():
    assert not rules.should_stop(10.0, 30.0, None)
    assert not rules.should_stop(10.0, 30.0, 0.99)
    assert rules.should_stop(10.0, 30.0, 1.0)
    assert rules.should_stop(30.0, 30.0, 0.2)


def test_total_timesteps_is_the_measured_rate_times_the_budget_in_whole_vector_steps():
    # 5000 steps in 2 s = 2500 steps/s; 300 s -> 750000, already a multiple of 16
    assert rules.timesteps_for_budget(5000, 2.0, 300.0, 16) == 750_000
    # 1000 steps/s x 10 s = 10000, rounded up to a multiple of 128
    assert rules.timesteps_for_budget(1000, 1.0, 10.0, 128) == 10_112
    with pytest.raises(ValueError, match="seconds"):
        rules.timesteps_for_budget(1000, 0.0, 10.0, 16)


def test_dqn_exploration_decays_within_the_sized_run():
    total = rules.timesteps_for_budget(3000, 1.0, 300.0, 16)
    cfg = rules.sb3_hyperparameters("dqn", 16, (128, 128), total)
    # epsilon reaches its floor after exploration_fraction x total steps, well inside the budget
    assert cfg["total_timesteps"] == total
    assert cfg["hyperparameters"]["exploration_fraction"] * total / 3000.0 < 300.0 * 0.5
    # the zoo's gradient steps per call at its one env (train_freq), not one per transition of 16 envs
    assert cfg["hyperparameters"]["gradient_steps"] == cfg["hyperparameters"]["train_freq"] == 4
    literal = rules.sb3_hyperparameters("dqn", 16, (128, 128), total, {"gradient_steps": -1})
    assert literal["hyperparameters"]["gradient_steps"] == -1 and literal["changed"] == {"gradient_steps": -1}


def test_ppo_keeps_the_zoo_minibatch_count_with_our_env_count():
    for n_envs in (8, 16, 128):
        hp = rules.sb3_hyperparameters("ppo", n_envs, (128, 128), 10**6)["hyperparameters"]
        assert hp["n_steps"] * n_envs // hp["batch_size"] == 16
    zoo = rules.sb3_hyperparameters("ppo", 8, (64, 64), 10**6)["hyperparameters"]
    assert zoo["batch_size"] == rules.ZOO_PPO["batch_size"]   # at the zoo's own n_envs: unchanged
    cfg = rules.sb3_hyperparameters("ppo", 128, (128, 128), 10**6)
    assert cfg["normalize"] and cfg["policy"]["net_arch"] == {"pi": [128, 128], "vf": [128, 128]}
    with pytest.raises(ValueError, match="algo"):
        rules.sb3_hyperparameters("a2c", 8, (64,), 1)


def test_speedup_is_sb3_time_to_its_best_over_ours_to_that_level():
    sb3 = [(0.5, 0.2), (10.0, 0.8), (40.0, 0.9), (80.0, 0.85)]
    ours = [(0.5, 0.5), (2.0, 0.88), (4.0, 0.93), (8.0, 0.97)]
    r = rules.speedup(sb3, ours)
    assert (r["level"], r["sb3_s"], r["ours_s"]) == (0.9, 40.0, 4.0)
    assert r["speedup"] == pytest.approx(10.0)
    assert rules.speedup(sb3, [(0.5, 0.1), (9.0, 0.89)])["speedup"] is None   # never reached


@pytest.mark.parametrize("shaping", [1.0, 0.0])
def test_the_gym_env_pays_the_trainers_reward(shaping):
    """UavCrowd-NavLocal-v0 and TrainEnv on the same map with the same actions: the same
    observation and per-step reward, shaped (TRAIN_WEIGHTS: both step_reward with the
    capped BFS potential) or not (shaping 0, the env's default)."""
    from dataclasses import replace

    from sim_world.core.gym_env import UavNavEnv
    from sim_world.core.observation import ObservationSpec
    from uav_agent.core.envs import TRAIN_WEIGHTS, TrainEnv
    from uav_agent.core.training import training_source

    cfg, weights = training_source(8), replace(TRAIN_WEIGHTS, shaping=shaping)
    gym_env = UavNavEnv(cfg, 8, weights, obs_mode="local")
    ours = TrainEnv(cfg, n_envs=1, seed=7, pool_size=1, pool_start=1, weights=weights,
                    obs_spec=ObservationSpec("local"))
    obs_g, _ = gym_env.reset(seed=7)
    np.testing.assert_array_equal(obs_g, ours.reset()[0])
    rng = np.random.default_rng(0)
    episodes = 0
    for k in range(60):   # the pool holds that one map: TrainEnv starts it again, as reset(seed=7) does
        a = int(rng.integers(0, 8))
        obs_g, r_g, term, trunc, _ = gym_env.step(a)
        obs_o, r_o, _, _, final_o, _, _ = ours.step(np.array([a]))
        assert r_g == pytest.approx(float(r_o[0]), abs=1e-5), f"step {k}"
        np.testing.assert_array_equal(obs_g, final_o[0])
        if term or trunc:
            episodes += 1
            np.testing.assert_array_equal(gym_env.reset(seed=7)[0], obs_o[0])
    assert episodes >= 1


def test_sb3_changes_name_the_algorithm_and_a_key_of_its_entry():
    changes = rules.parse_changes(["dqn.gradient_steps=4", "ppo.n_steps=32"])
    assert changes == {"ppo": {"n_steps": 32}, "dqn": {"gradient_steps": 4}}
    cfg = rules.sb3_hyperparameters("dqn", 16, (128, 128), 1000, changes["dqn"])
    assert cfg["hyperparameters"]["gradient_steps"] == 4 and cfg["changed"] == {"gradient_steps": 4}
    with pytest.raises(ValueError, match="KEY=VALUE"):
        rules.parse_changes(["gradient_steps=4"])
    with pytest.raises(ValueError, match="n_steps"):
        rules.sb3_hyperparameters("dqn", 16, (128,), 1000, {"n_steps": 8})


def test_speedups_at_each_level_sb3_reached():
    sb3 = [(1.0, 0.5), (20.0, 0.8), (60.0, 0.9)]
    ours = [(1.0, 0.6), (4.0, 0.85)]
    assert rules.speedups_at(sb3, ours, (0.5, 0.8, 0.9, 0.95)) == {0.5: 1.0, 0.8: 5.0, 0.9: None}


def test_ours_config_is_the_shipped_one_with_the_named_changes_only():
    import training_speed as race

    shipped = race.shipped_config("ppo")
    changed = race.shipped_config("ppo", {"epochs": 3})
    assert {k for k in shipped if shipped[k] != changed[k]} == {"epochs"} and changed["epochs"] == 3
    with pytest.raises(ValueError, match=r"^ppo\.epoch: not a hyperparameter of ours"):
        race.shipped_config("ppo", {"epoch": 8})

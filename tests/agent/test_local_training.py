"""Training in the `local` mode: N UAVs share a map and the network; the checkpoint records the
mode and window, loads without torch, and is refused where another observation is wanted."""
import json

import numpy as np
import pytest

from sim_world.core.config import ScenarioConfig
from sim_world.core.observation import ObservationSpec, check_compatible, local_obs_dim
from uav_agent.core.envs import TrainEnv
from uav_agent.core.evaluation import evaluate_policy
from uav_agent.core.policy import LOCAL_SHIPPED, load_policy, save_checkpoint
from uav_agent.core.training import train

COOP = ScenarioConfig(grid_size=8, obstacle_density=0.1, n_uavs=3, action_set=8, t_max=30)


def test_train_env_local_streams_are_the_observer_rows():
    env = TrainEnv(COOP, 4, 0, pool_size=8, obs_spec=ObservationSpec("local", 2))
    obs = env.reset()
    assert obs.shape == (4 * 3, local_obs_dim(2)) and env.obs_dim == local_obs_dim(2)
    o2, r, done, mask, *_ = env.step(np.zeros(12, np.int64))
    assert o2.shape == obs.shape and r.shape == (12,)


def test_cooperative_local_ppo_checkpoint_records_its_spec(tmp_path):
    net, hist, meta = train("ppo", COOP, steps=4 * 16 * 3 * 3, seed=1, n_envs=4, rollout=16, pool_size=8,
                            hidden=(16, 16), obs_mode="local", obs_radius=2)
    assert len(hist) >= 2 and meta["n_uavs"] == 3
    assert (meta["obs_mode"], meta["obs_radius"], meta["obs_dim"]) == ("local", 2, local_obs_dim(2))
    assert meta["hyperparameters"]["obs_mode"] == "local"
    save_checkpoint(net, meta, tmp_path, "tiny_local")
    pol = load_policy(tmp_path / "tiny_local.pt")
    assert pol.obs_spec == ObservationSpec("local", 2, 8)
    check_compatible(pol.obs_spec, ObservationSpec("local", 2, 8))
    with pytest.raises(ValueError, match="radius, obs_dim differ"):
        check_compatible(pol.obs_spec, ObservationSpec("local", 3, 8))
    res = evaluate_policy(pol, ScenarioConfig(grid_size=8, n_uavs=1, t_max=30), n_maps=6)
    assert res["episodes"] == 6 and 0.0 <= res["success"][0] <= 1.0
    assert json.loads((tmp_path / "tiny_local.json").read_text())["obs_mode"] == "local"


def test_evaluate_runs_the_baselines_in_their_own_modes():
    cfg = ScenarioConfig(n_uavs=1)
    geo = evaluate_policy(load_policy("greedy_geodesic"), cfg, n_maps=20)
    direct = evaluate_policy(load_policy("greedy_direction"), cfg, n_maps=20)
    assert geo["success"][0] == 1.0 and geo["reach_ratio"][0] == 1.0  # the oracle's shortest path
    assert direct["success"][0] <= geo["success"][0]


@pytest.mark.parametrize("name", LOCAL_SHIPPED)
def test_shipped_local_checkpoints_load_by_name_without_torch(name):
    import subprocess
    import sys
    code = ("import sys; from uav_agent.core.policy import load_policy; "
            f"p = load_policy({name!r}); "
            "print(p.obs_spec.describe(), p.meta['n_uavs'], p.meta['hyperparameters']['obs_mode'], 'torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    a = 4 if "4" in name else 8
    assert out == f"mode=local, radius=3, obs_dim=156, action_set=A{a} 5 local False"
    from uav_agent.core.policy import CHECKPOINT_DIR
    assert sum((CHECKPOINT_DIR / f"{name}.{e}").stat().st_size for e in ("pt", "npz")) < 1_000_000
    meta = json.loads((CHECKPOINT_DIR / f"{name}.json").read_text())
    assert meta["algo"] == name[:3] and meta["action_set"] == a and meta["seed"] == 0


def test_guided_training_steers_to_the_shortest_routes_waypoint_on_a_family_mix():
    from sim_world.core.scenario_io import family_scenario
    mix = tuple(family_scenario(f).replace(n_uavs=3) for f in ("uniform", "maze"))
    env = TrainEnv(mix, 4, 0, pool_size=8, obs_spec=ObservationSpec("local", 3), guide_lookahead=2,
                   guide_share=1.0)
    assert {s.config.map_family for s in env.pool} == {"uniform", "maze"}
    obs = env.reset()
    pos, way = env.world.positions, env._waypoints()
    d = env.fields[env.idx][np.arange(4)[:, None], pos[..., 0], pos[..., 1]]
    dw = env.fields[env.idx][np.arange(4)[:, None], way[..., 0], way[..., 1]]
    assert (dw == np.maximum(d - 2, 0)).all()     # two cells down a shortest path (or the goal)
    scale = 1.0 / (env.G - 1)
    np.testing.assert_allclose(obs[:, 2:4], way.reshape(-1, 2) * scale, rtol=1e-6)  # the goal entries
    with pytest.raises(ValueError, match="guide_lookahead"):
        TrainEnv(COOP, 2, 0, pool_size=4, guide_lookahead=2, obs_spec=ObservationSpec("bfs_oracle"))   # refused
    net, hist, meta = train("ppo", mix, steps=4 * 16 * 3 * 2, seed=1, n_envs=4, rollout=16, pool_size=8,
                            hidden=(16, 16), obs_mode="local", guide_lookahead=2)
    assert meta["families"] == ["uniform", "maze"] and meta["hyperparameters"]["guide_lookahead"] == 2


def test_team_view_gives_each_uav_its_own_then_its_map_mates_observations():
    from uav_agent.core.ppo import team_view

    obs = np.arange(2 * 3 * 2, dtype=np.float32).reshape(6, 2)   # 2 maps x 3 UAVs, D = 2
    view = team_view(obs, 3)
    assert view.shape == (6, 6)
    assert view[1].tolist() == [*obs[1], *obs[2], *obs[0]]        # map 0, UAV 1: own, 2, 0
    assert view[5].tolist() == [*obs[5], *obs[3], *obs[4]]        # map 1, UAV 2: own, 0, 1
    assert team_view(obs, 1) is obs


def test_a_team_critic_reads_the_whole_map_and_its_checkpoint_reloads(tmp_path):
    from uav_agent.core.policy import load_network

    net, hist, meta = train("ppo", COOP, steps=4 * 16 * 3 * 2, seed=1, n_envs=4, rollout=16, pool_size=8,
                            hidden=(16, 16), obs_mode="local", obs_radius=2, critic="team")
    d = local_obs_dim(2)
    assert net.actor[0].in_features == d and net.critic[0].in_features == 3 * d
    assert meta["critic_dim"] == 3 * d and meta["hyperparameters"]["critic"] == "team"
    assert np.isfinite(hist[-1]["value_loss"])
    save_checkpoint(net, meta, tmp_path, "tiny_team")
    again, _ = load_network(tmp_path / "tiny_team.pt")
    assert again.critic[0].in_features == 3 * d
    assert load_policy(tmp_path / "tiny_team.pt").obs_spec == ObservationSpec("local", 2, 8)   # the actor flies alone
    with pytest.raises(ValueError, match="^critic: must be one of"):
        train("ppo", COOP, steps=64, n_envs=4, rollout=16, pool_size=8, hidden=(16, 16), critic="global")

"""Observation modes: the `local` window (vectorized == one-UAV), specs and their checker."""
import numpy as np
import pytest
from sim_helpers import make_spec

from sim_world.core.batch import BatchWorld
from sim_world.core.config import ScenarioConfig
from sim_world.core.observation import (OBS_DIM, LocalObserver, ObservationSpec, build_observations,
                                        check_compatible, local_fields, local_obs_dim, observe,
                                        observe_local_one)
from sim_world.core.scenario import sample_episodes


def _air(w, b, i):
    present = w.alive[b] & w.enabled[b] & ~w.arrived[b]
    return [w.positions[b, j] for j in range(w.N) if j != i and present[j]]


@pytest.mark.parametrize("tables", [True, False])
@pytest.mark.parametrize("grid,radius,mode", [(16, 3, "penalty"), (9, 1, "hard"), (12, 5, "penalty")])
def test_vectorized_local_equals_one_uav_path_on_random_worlds(grid, radius, mode, tables):
    cfg = ScenarioConfig(grid_size=grid, n_uavs=5, restricted_zones=3, restricted_mode=mode,
                         obstacle_density=0.2, start_mode="random", p_drop=0.3)
    specs = sample_episodes(cfg, 11, 6)
    w = BatchWorld(specs)
    obs = LocalObserver(radius, table_bytes=2**30 if tables else 0)
    rng = np.random.default_rng(radius)
    for t in range(25):
        w.set_enabled(rng.random((w.B, w.N)) < 0.8)
        if t == 12:  # new maps for half the envs: the observer must re-read them
            w.reset_envs([0, 2, 4], sample_episodes(cfg, 12, 3))
        if t == 18:  # a map seen before comes back (the tables find it by its cells)
            w.reset_envs([1], [specs[0]])
        rep = rng.random((w.B, w.N)).astype(np.float32)
        got = obs(w, rep)
        assert obs.use_tables == tables
        assert got.shape == (w.B, w.N, local_obs_dim(radius)) and got.dtype == np.float32
        for b in range(w.B):
            grid_map = w.specs[b].grid
            for i in range(w.N):
                one = observe_local_one(grid_map.blocked(), grid_map.penalty(), w.positions[b, i],
                                        w.targets[b, i], float(w.energy[b, i]), float(rep[b, i]),
                                        _air(w, b, i), radius)
                assert np.array_equal(got[b, i], one), (t, b, i)
        w.step(rng.integers(0, 8, (w.B, w.N)))


def test_local_window_contents_by_hand():
    # 8x8, UAV 0 at (0, 0), obstacle (1, 1), penalty cell (0, 1), UAV 1 at (1, 0)
    s = make_spec(size=8, obstacles=[(1, 1)], starts=((0, 0), (1, 0)), goal=(7, 4),
                  restricted=[(0, 1)], restricted_mode="penalty")
    w = BatchWorld([s])
    o = LocalObserver(1)(w)[0, 0]
    names = local_fields(1)
    assert len(names) == o.size == 9 + 27
    val = dict(zip(names, o.tolist()))
    assert val["dx"] == pytest.approx(7 / 7) and val["dy"] == pytest.approx(4 / 7) and val["cell"] == pytest.approx(1 / 7)
    for i in (-1, 0, 1):
        assert val[f"blocked_-1_{i}"] == 1 and val[f"blocked_{i}_-1"] == 1  # off the grid
    assert val["blocked_1_1"] == 1 and val["blocked_0_1"] == 0 and val["penalty_0_1"] == 1
    assert val["uav_1_0"] == 1 and val["uav_0_0"] == 0 and sum(val[f"uav_{i}_{j}"] for i in (-1, 0, 1)
                                                              for j in (-1, 0, 1)) == 1
    w.set_enabled(np.array([[True, False]]))  # a UAV not in the air is not seen
    assert LocalObserver(1)(w)[0, 0, 9 + 2 * 9:].sum() == 0  # channel-major: the uav channel last


def test_local_window_sees_nothing_beyond_it():
    a = make_spec(size=12, obstacles=[(10, 10)], goal=(11, 11))
    b = make_spec(size=12, obstacles=[(5, 6)], goal=(11, 11))
    oa, ob = (LocalObserver(3)(BatchWorld([s]))[0, 0] for s in (a, b))
    assert np.array_equal(oa, ob)  # (10, 10) lies outside R = 3 of (0, 0); (5, 6) too
    c = make_spec(size=12, obstacles=[(3, 2)], goal=(11, 11))
    assert not np.array_equal(oa, LocalObserver(3)(BatchWorld([c]))[0, 0])


def test_observe_dispatch_and_bfs_oracle_unchanged():
    w = BatchWorld(sample_episodes(ScenarioConfig(), 3, 4))
    assert np.array_equal(observe(w, ObservationSpec("bfs_oracle")), build_observations(w))
    assert ObservationSpec() == ObservationSpec("local", 3)   # the paper's o_t is the default
    assert observe(w, ObservationSpec("local", 2)).shape == (4, 5, local_obs_dim(2))
    with pytest.raises(ValueError, match="observer: radius"):
        observe(w, ObservationSpec("local", 2), observer=LocalObserver(3))


def test_spec_dims_meta_and_checker():
    assert ObservationSpec("bfs_oracle").obs_dim == OBS_DIM and ObservationSpec().obs_dim == 9 + 3 * 49
    assert ObservationSpec("bfs_oracle", 5).radius is None
    local = ObservationSpec("local", 3, 8)
    assert ObservationSpec.from_meta({**local.to_meta(), "action_set": 8}) == local
    oracle4 = ObservationSpec("bfs_oracle", action_set=4)
    assert ObservationSpec.from_meta({"obs_dim": 32, "action_set": 4}) == oracle4   # before the modes
    assert ObservationSpec.from_meta({"obs_mode": "edge_context", "action_set": 4}) == oracle4   # its old name
    check_compatible(local, ObservationSpec("local", 3))  # action set None matches any
    with pytest.raises(ValueError) as e:
        check_compatible(local, ObservationSpec("bfs_oracle", action_set=8))
    msg = str(e.value)
    assert "mode=local, radius=3, obs_dim=156" in msg and "mode=bfs_oracle" in msg and "mode, radius, obs_dim" in msg
    with pytest.raises(ValueError, match="radius, obs_dim differ"):
        check_compatible(local, ObservationSpec("local", 2, 8))
    with pytest.raises(ValueError, match="action_set differ"):
        check_compatible(local, ObservationSpec("local", 3, 4))
    with pytest.raises(ValueError, match="obs_dim: checkpoint records 32"):
        ObservationSpec.from_meta({"obs_mode": "local", "obs_radius": 3, "obs_dim": 32})
    for bad, field in (({"mode": "global"}, "mode"), ({"mode": "local", "radius": 0}, "radius"),
                       ({"mode": "local", "radius": 2.5}, "radius"), ({"action_set": 6}, "action_set")):
        with pytest.raises(ValueError, match=f"^{field}:"):
            ObservationSpec(**bad)


def test_map_tables_compact_when_full_and_stay_exact():
    cfg = ScenarioConfig(grid_size=8, n_uavs=2, obstacle_density=0.2, start_mode="random")
    w = BatchWorld(sample_episodes(cfg, 0, 2))
    obs = LocalObserver(2, max_tables=0)   # room for B + 64 maps only
    keep = w.specs[1]  # env 1 keeps its first map through every compaction
    for k, spec in enumerate(sample_episodes(cfg, 1, 150)):
        w.reset_envs([0], [spec])
        got = obs(w)
        assert obs.use_tables and len(obs._keys) <= w.B + 64
        for b in range(2):
            g = w.specs[b].grid
            for i in range(2):
                one = observe_local_one(g.blocked(), g.penalty(), w.positions[b, i], w.targets[b, i],
                                        float(w.energy[b, i]), None, _air(w, b, i), 2)
                assert np.array_equal(got[b, i], one), (k, b, i)
    assert w.specs[1] is keep


def test_a_pool_of_maps_flown_again_is_not_rebuilt():
    """A trainer cycles through its pool of maps: each map's table is built once, then found."""
    cfg = ScenarioConfig(grid_size=8, n_uavs=1, obstacle_density=0.2, start_mode="random")
    w = BatchWorld(sample_episodes(cfg, 0, 2))
    obs = LocalObserver(2)
    pool = sample_episodes(cfg, 1, 120)   # more maps than B + 64
    for _ in range(2):
        for spec in pool:
            w.reset_envs([0], [spec])
            obs(w)
    assert len(obs._keys) == len({s.grid.obstacles.tobytes() for s in pool} | {w.specs[1].grid.obstacles.tobytes()})

"""Baselines: greedy_direction (local window only), greedy_geodesic (bfs_oracle oracle), random."""
import json

import numpy as np
import pytest

from sim_world.core.batch import BatchWorld
from sim_world.core.config import ScenarioConfig
from sim_world.core.distance import distance_field
from sim_world.core.grid_map import GridMap
from sim_world.core.observation import (LocalObserver, ObservationSpec, build_observations,
                                        check_compatible)
from sim_world.core.scenario import FixedMap, Task, sample_episode
from uav_agent.core.policy import BASELINE_NAMES, LOCAL_SHIPPED, ORACLE_SHIPPED, POLICY_NAMES, SHIPPED, load_policy


def make_spec(size, starts, goal, obstacles=()):
    """A fixed map's episode: obstacles, UAV starts, one task at goal, plenty of energy."""
    cfg = ScenarioConfig(grid_size=size, n_uavs=len(starts), n_tasks=1, obstacle_count=len(obstacles),
                         energy_budget=1000.0)
    grid = GridMap.from_cells(size, obstacles, region_center=goal)
    return sample_episode(FixedMap(cfg, grid, np.array(starts), (Task(0, goal, 1.0, 1.0, 100, 1.0),)), 0)


def _fly(spec, policy, t_max=60):
    """Steps until UAV 0 arrives (None if it does not within t_max)."""
    w = BatchWorld([spec])
    w.set_targets(np.array([[spec.tasks[0].goal]]), 0.0)
    local = LocalObserver(getattr(policy.obs_spec, "radius", None) or 3)
    for t in range(1, t_max + 1):
        obs = local(w) if policy.obs_spec.mode == "local" else build_observations(w)
        w.step(policy.act(obs[0])[None] if obs.shape[1] > 1 else np.array([[policy.act(obs[0, 0])]]))
        if w.arrived[0, 0]:
            return t
    return None


U_TRAP = [(4, y) for y in range(2, 9)] + [(x, 8) for x in range(1, 5)] + [(x, 2) for x in range(1, 5)]


def test_greedy_direction_flies_straight_on_an_open_map_and_steps_around_a_wall():
    assert _fly(make_spec(size=12, starts=((1, 1),), goal=(9, 5)), load_policy("greedy_direction")) == 8
    # wall cell straight ahead: one free detour, still Chebyshev-short
    steps = _fly(make_spec(size=12, obstacles=[(2, 1)], starts=((1, 1),), goal=(9, 1)), load_policy("greedy_direction"))
    assert steps == 8


def test_greedy_direction_is_myopic_in_a_u_trap_and_the_geodesic_oracle_is_not():
    spec = make_spec(size=12, obstacles=U_TRAP, starts=((2, 5),), goal=(10, 5))
    assert _fly(spec, load_policy("greedy_direction")) is None
    d = distance_field(~spec.grid.blocked(), (10, 5), 8)
    assert _fly(spec, load_policy("greedy_geodesic")) == d[2, 5]


def test_greedy_direction_avoids_uavs_in_the_air_and_reads_cells_from_the_window():
    spec = make_spec(size=10, starts=((1, 1), (2, 2)), goal=(8, 8))
    w = BatchWorld([spec])
    w.set_targets(np.array([[(8, 8), (8, 8)]]), 0.0)
    pol = load_policy("greedy_direction", radius=2)
    o = LocalObserver(2)(w)[0]
    assert pol.act(o[0]) in (0, 1)  # NE (index 4) holds UAV 1: N or E instead
    assert pol.act(o[1]) == 4
    assert np.array_equal(pol.act(o), [pol.act(o[0]), 4])


def test_greedy_geodesic_is_the_progress_argmax():
    rng = np.random.default_rng(0)
    obs = rng.uniform(-1, 1, (50, 32)).astype(np.float32)
    for a in (4, 8):
        assert np.array_equal(load_policy("greedy_geodesic", action_set=a).act(obs), obs[:, 24:24 + a].argmax(1))


def test_random_is_seeded_and_uniform_over_the_action_set():
    obs = np.zeros((4000, 32), np.float32)
    a = load_policy("random", seed=3).act(obs)
    assert np.array_equal(a, load_policy("random", seed=3).act(obs))
    assert not np.array_equal(a, load_policy("random", seed=4).act(obs))
    counts = np.bincount(a, minlength=8)
    assert counts.size == 8 and counts.min() > 400
    assert load_policy("random", action_set=4).act(obs).max() == 3


def test_names_specs_and_bad_input():
    assert set(BASELINE_NAMES) == {"greedy_direction", "greedy_geodesic", "random"}
    assert POLICY_NAMES == SHIPPED + BASELINE_NAMES and SHIPPED == LOCAL_SHIPPED + ORACLE_SHIPPED
    with pytest.raises(ValueError, match=r"policy: 'ppo8' is now 'ppo8_oracle' .*bfs_oracle.*ppo8_local"):
        load_policy("ppo8")   # the oracle's old name
    g = load_policy("greedy_direction", action_set=4, radius=2)
    assert g.obs_spec == ObservationSpec("local", 2, 4) and g.obs_dim == 9 + 75 and g.action_set == 4
    with pytest.raises(ValueError, match=r"obs: shape must be \(84,\)"):
        g.act(np.zeros(32))
    with pytest.raises(ValueError, match="observation: checkpoint"):
        check_compatible(load_policy("ppo8_oracle").obs_spec, ObservationSpec("local", 3, 8))
    check_compatible(load_policy("ppo8_oracle").obs_spec, ObservationSpec("bfs_oracle", action_set=8))
    with pytest.raises(ValueError, match="policy: 'greedy'"):
        load_policy("greedy")


def test_checkpoint_of_another_mode_is_refused_naming_both(tmp_path):
    from uav_agent.core.policy import CHECKPOINT_DIR
    for ext in ("pt", "npz"):
        (tmp_path / f"x.{ext}").write_bytes((CHECKPOINT_DIR / f"ppo8_oracle.{ext}").read_bytes())
    meta = json.loads((CHECKPOINT_DIR / "ppo8_oracle.json").read_text())
    (tmp_path / "x.json").write_text(json.dumps({**meta, "obs_mode": "local", "obs_radius": 3}))
    with pytest.raises(ValueError, match="obs_dim: checkpoint records 32"):
        load_policy(tmp_path / "x.pt")

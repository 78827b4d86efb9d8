"""Stressors, seeding and determinism: exact unreliable count, dropout ticks, batch == B=1."""
import numpy as np
import pytest
from sim_helpers import make_spec

from sim_world.core.batch import BatchWorld
from sim_world.core.config import ScenarioConfig
from sim_world.core.scenario import NEVER, rng_for, sample_episode, sample_episodes


@pytest.mark.parametrize("r,n,expected", [(0.0, 5, 0), (0.2, 5, 1), (0.4, 5, 2), (0.5, 5, 3), (1.0, 7, 7)])
def test_exact_unreliable_count(r, n, expected):
    cfg = ScenarioConfig(n_uavs=n, unreliable_ratio=r)
    for ep in range(5):
        assert sample_episode(cfg, 11, ep).unreliable.sum() == expected


def test_unreliable_sets_nest_as_r_grows():
    a = sample_episode(ScenarioConfig(n_uavs=10, unreliable_ratio=0.2), 4, 0).unreliable
    b = sample_episode(ScenarioConfig(n_uavs=10, unreliable_ratio=0.4), 4, 0).unreliable
    assert (a <= b).all() and b.sum() == 4


def test_dropout_ticks_drawn_in_range_with_rate():
    cfg = ScenarioConfig(n_uavs=20, p_drop=0.3, t_max=50)
    ticks = np.concatenate([s.dropout_tick for s in sample_episodes(cfg, 2, 40)])
    dropped = ticks[ticks != NEVER]
    assert ((dropped >= 1) & (dropped < 50)).all()
    assert 0.2 < len(dropped) / len(ticks) < 0.4
    assert (sample_episode(cfg.replace(p_drop=0.0), 2, 0).dropout_tick == NEVER).all()


def test_dropout_semantics_uav_acts_until_its_tick():
    spec = make_spec(starts=[(0, 0), (4, 0)])
    spec.dropout_tick[:] = [3, NEVER]
    w = BatchWorld([spec])
    acted = [w.step(np.array([[0, 0]])).acted[0].tolist() for _ in range(5)]
    assert acted == [[True, True]] * 3 + [[False, True]] * 2
    assert w.positions[0, 0].tolist() == [0, 3] and not w.alive[0, 0]


def test_action_noise_replaces_only_unreliable_actions():
    spec = make_spec(starts=[(0, 0), (7, 0)], unreliable_ratio=0.5, unreliable_action_noise=1.0,
                     unreliable_delivery_failure=1.0, energy=(1e6,))
    bad = int(np.flatnonzero(spec.unreliable)[0])
    w = BatchWorld([spec])
    for t in range(30):
        info = w.step(np.zeros((1, 2), int))
        assert info.actions[0, bad] == spec.noise_action[bad, t] or not info.acted[0, bad]
        assert info.actions[0, 1 - bad] == 0 and not info.noise_replaced[0, 1 - bad]


def test_delivery_failure_on_arrival_for_unreliable():
    spec = make_spec(starts=[(0, 0), (2, 0)], goal=(1, 0), unreliable_ratio=1.0,
                     unreliable_delivery_failure=1.0, unreliable_action_noise=0.0)
    info = BatchWorld([spec]).step(np.array([[1, 3]]))
    assert info.reached[0].all() and info.delivery_failed[0].all()
    spec = make_spec(starts=[(0, 0)], goal=(1, 0), unreliable_ratio=0.0, unreliable_delivery_failure=1.0)
    assert not BatchWorld([spec]).step(np.array([[1]])).delivery_failed.any()


def test_rng_for_is_order_free_and_distinct():
    a = rng_for(5, 3, "dropout", 2).random(4)
    rng_for(5, 3, "map").random(100)  # another component in between changes nothing
    assert np.array_equal(a, rng_for(5, 3, "dropout", 2).random(4))
    assert not np.array_equal(a, rng_for(5, 3, "dropout", 1).random(4))
    assert not np.array_equal(a, rng_for(5, 4, "dropout", 2).random(4))


STRESSED = ScenarioConfig(unreliable_ratio=0.4, p_drop=0.2, obstacle_density=0.25, t_max=60)


def _fields(info):
    return {k: np.array(v) for k, v in vars(info).items()}


def test_two_instances_same_seed_step_identically():
    specs_a, specs_b = sample_episodes(STRESSED, 9, 8), sample_episodes(STRESSED, 9, 8)
    wa, wb = BatchWorld(specs_a), BatchWorld(specs_b)
    ra, rb = np.random.default_rng(1), np.random.default_rng(1)
    for _ in range(60):
        ia, ib = wa.step(ra.integers(0, 8, (8, 5))), wb.step(rb.integers(0, 8, (8, 5)))
        fa, fb = _fields(ia), _fields(ib)
        assert all(np.array_equal(fa[k], fb[k]) for k in fa)
        assert np.array_equal(wa.positions, wb.positions) and np.array_equal(wa.energy, wb.energy)


def test_batch_equals_single_env_runs():
    specs = sample_episodes(STRESSED, 21, 6)
    acts = np.random.default_rng(2).integers(0, 8, (60, 6, 5))
    batch = BatchWorld(specs)
    singles = [BatchWorld([s]) for s in specs]
    for t in range(60):
        info = _fields(batch.step(acts[t]))
        for b, w in enumerate(singles):
            one = _fields(w.step(acts[t, b:b + 1]))
            for k in info:
                assert np.array_equal(info[k][b:b + 1], one[k]), (t, b, k)
    for b, w in enumerate(singles):
        assert np.array_equal(batch.positions[b], w.positions[0])
        assert np.array_equal(batch.collisions[b], w.collisions[0])


def test_reset_envs_restarts_only_listed_envs():
    specs = sample_episodes(ScenarioConfig(), 1, 3)
    w = BatchWorld(specs)
    for _ in range(5):
        w.step(np.ones((3, 5), int))
    w.reset_envs([1], [sample_episode(ScenarioConfig(), 1, 7)])
    assert w.tick.tolist() == [5, 0, 5]
    assert np.array_equal(w.positions[1], sample_episode(ScenarioConfig(), 1, 7).starts)

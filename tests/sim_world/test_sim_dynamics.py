"""Dynamics of the batch world: collisions, clipping, energy, reach, conflicts, t_max, zones."""
import math

import numpy as np
import pytest
from sim_helpers import make_spec

from sim_world.core.batch import BatchWorld

N_, E_, S_, W_, NE, SE, SW, NW = range(8)


def step1(world, *acts):
    return world.step(np.array([acts]))


def test_bounce_collision_stays_and_continues():
    w = BatchWorld([make_spec(obstacles=[(1, 0)])])
    info = step1(w, E_)
    assert info.collided[0, 0] and not info.moved[0, 0]
    assert w.positions[0, 0].tolist() == [0, 0] and w.alive[0, 0]
    assert w.collisions[0, 0] == 1
    info = step1(w, N_)
    assert info.moved[0, 0] and w.positions[0, 0].tolist() == [0, 1]


def test_terminal_collision_stops_the_uav():
    w = BatchWorld([make_spec(obstacles=[(1, 0)], collision_mode="terminal")])
    info = step1(w, E_)
    assert info.collided[0, 0] and info.crashed[0, 0] and not w.alive[0, 0]
    assert info.done[0] and info.all_stopped[0]
    info = step1(w, N_)
    assert not info.acted[0, 0] and w.positions[0, 0].tolist() == [0, 0]


def test_off_grid_move_is_clipped_in_place():
    w = BatchWorld([make_spec()])
    info = step1(w, SW)
    assert info.clipped[0, 0] and not info.collided[0, 0] and not info.moved[0, 0]
    assert w.positions[0, 0].tolist() == [0, 0] and w.clipped_moves[0, 0] == 1


def test_energy_drain_straight_and_diagonal():
    w = BatchWorld([make_spec(energy=(10.0,))])
    info = step1(w, N_)
    assert info.energy_drained[0, 0] == pytest.approx(0.1)
    info = step1(w, NE)
    assert info.energy_drained[0, 0] == pytest.approx(math.sqrt(2) / 10, rel=1e-6)
    assert w.energy[0, 0] == pytest.approx(1 - 0.1 - math.sqrt(2) / 10, rel=1e-5)


def test_zero_energy_stops():
    w = BatchWorld([make_spec(energy=(2.0,))])
    step1(w, N_)
    info = step1(w, N_)
    assert info.out_of_energy[0, 0] and w.energy[0, 0] == 0.0 and not w.alive[0, 0]
    info = step1(w, N_)
    assert not info.acted[0, 0] and w.positions[0, 0].tolist() == [0, 2]


def test_reach_goal_cell_and_region_radius():
    w = BatchWorld([make_spec(goal=(2, 2))])
    assert not step1(w, NE).reached[0, 0]
    info = step1(w, NE)
    assert info.reached[0, 0] and w.arrived[0, 0] and w.reach_tick[0, 0] == 2 and info.done[0]
    w = BatchWorld([make_spec(goal=(3, 3), radius=1.5)])
    assert not step1(w, NE).reached[0, 0]
    assert step1(w, NE).reached[0, 0]  # (2, 2) is within 1.5 of (3, 3)


def test_redispatch_after_arrival():
    w = BatchWorld([make_spec(goal=(1, 1))])
    assert step1(w, NE).reached[0, 0]
    assert not step1(w, N_).acted[0, 0]
    w.set_targets([[5, 1]], env_ids=[0], uav_ids=[0])
    assert not w.arrived[0, 0] and step1(w, E_).acted[0, 0]


def test_conflict_counted():
    w = BatchWorld([make_spec(starts=[(0, 0), (2, 0), (5, 5)])])
    info = step1(w, E_, W_, N_)
    assert info.conflict[0].tolist() == [True, True, False]
    assert info.conflicts[0] == 1 and w.conflicts[0] == 1


def test_conflict_large_n_matches_bruteforce():
    rng = np.random.default_rng(3)
    starts = [(x, y) for x in range(0, 8, 2) for y in range(0, 8, 2)] + [(1, 1), (3, 3), (5, 5), (7, 7)]
    w = BatchWorld([make_spec(starts=starts, goal=(7, 0))] * 3)
    for _ in range(20):
        before = w.active.copy()
        info = w.step(rng.integers(0, 8, (3, len(starts))))
        pos = w.positions
        for b in range(3):
            cells = [tuple(pos[b, i]) for i in range(len(starts)) if before[b, i]]
            pairs = sum(cells[i] == cells[j] for i in range(len(cells)) for j in range(i + 1, len(cells)))
            assert info.conflicts[b] == pairs
            flags = [before[b, i] and cells.count(tuple(pos[b, i])) > 1 for i in range(len(starts))]
            assert info.conflict[b].tolist() == flags


def test_timeout_at_t_max():
    w = BatchWorld([make_spec(t_max=5)])
    for t in range(5):
        info = step1(w, N_ if t % 2 == 0 else S_)
        assert info.timeout[0] == (t == 4)
    assert w.tick[0] == 5 and not step1(w, N_).acted[0, 0] and w.tick[0] == 5


def test_hard_zone_rejects_penalty_zone_allows():
    w = BatchWorld([make_spec(restricted=[(1, 0)], restricted_mode="hard")])
    info = step1(w, E_)
    assert info.entered_restricted[0, 0] and not info.moved[0, 0] and not info.collided[0, 0]
    w = BatchWorld([make_spec(restricted=[(1, 0)], restricted_mode="penalty")])
    info = step1(w, E_)
    assert info.entered_restricted[0, 0] and info.moved[0, 0]


def test_disabled_uav_does_not_fly():
    w = BatchWorld([make_spec(starts=[(0, 0), (4, 4)])])
    w.deactivate([0], [1])
    info = step1(w, N_, N_)
    assert info.acted[0].tolist() == [True, False] and w.positions[0, 1].tolist() == [4, 4]
    w.activate([0], [1])
    assert step1(w, N_, N_).acted[0].tolist() == [True, True]


def test_bad_actions_rejected():
    w = BatchWorld([make_spec(action_set=4)])
    with pytest.raises(ValueError, match="actions"):
        step1(w, 4)
    with pytest.raises(ValueError, match="actions"):
        w.step(np.zeros((2, 1), int))

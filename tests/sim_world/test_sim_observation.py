"""The observation vector: batch builder == single-UAV builder, fields, BFS distances, reward."""
from collections import deque

import numpy as np
from sim_helpers import make_spec

from sim_world.core.actions import moves
from sim_world.core.batch import BatchWorld
from sim_world.core.config import ScenarioConfig
from sim_world.core.distance import UNREACHABLE, distance_fields
from sim_world.core.observation import OBS_DIM, build_observations, obs_fields, observe_one
from sim_world.core.reward import RewardWeights, geodesic_distance, step_reward
from sim_world.core.scenario import sample_episodes


def _bfs(passable, target, action_set):
    g = passable.shape[0]
    d = np.full((g, g), UNREACHABLE, dtype=np.int64)
    d[target] = 0
    q = deque([target])
    while q:
        x, y = q.popleft()
        for dx, dy in moves(action_set).tolist():
            c = (x + dx, y + dy)
            if 0 <= c[0] < g and 0 <= c[1] < g and passable[c] and d[c] == UNREACHABLE:
                d[c] = d[x, y] + 1
                q.append(c)
    return d


def test_wavefront_matches_queue_bfs():
    rng = np.random.default_rng(0)
    for action_set in (4, 8):
        passable = rng.random((6, 12, 12)) > 0.3
        targets = rng.integers(0, 12, (6, 2))
        passable[np.arange(6), targets[:, 0], targets[:, 1]] = True
        got = distance_fields(passable, targets, action_set)
        for m in range(6):
            assert np.array_equal(got[m], _bfs(passable[m], tuple(targets[m]), action_set))


def test_obs_fields_and_dim():
    names = obs_fields()
    assert len(names) == OBS_DIM == 32 and names[:6] == ["x", "y", "gx", "gy", "dx", "dy"]
    assert names[6] == "blocked_N" and names[22:24] == ["energy", "rep"] and names[-1] == "progress_NW"


def test_batch_observation_equals_observe_one():
    cfg = ScenarioConfig(restricted_zones=2, obstacle_density=0.25, p_drop=0.3)
    specs = sample_episodes(cfg, 4, 5)
    w = BatchWorld(specs)
    rng = np.random.default_rng(0)
    rep = rng.random((5, 5))
    for t in range(25):
        obs = build_observations(w, rep=rep)
        assert obs.shape == (5, 5, OBS_DIM) and obs.dtype == np.float32
        assert obs.min() >= -1 and obs.max() <= 1
        fields = w.distance_fields()
        present = w.alive & w.enabled & ~w.arrived
        for b in range(5):
            for n in range(5):
                others = [w.positions[b, j] for j in range(5) if j != n and present[b, j]]
                one = observe_one(w.blocked[b], w.positions[b, n], w.targets[b, n], float(w.energy[b, n]),
                                  float(rep[b, n]), others, fields[b, n])
                assert np.array_equal(one, obs[b, n]), (t, b, n)
        w.step(rng.integers(0, 8, (5, 5)))


def test_observation_content_on_hand_made_map():
    w = BatchWorld([make_spec(obstacles=[(1, 1)], starts=[(0, 0), (1, 0)], goal=(0, 3))])
    o = build_observations(w)[0, 0]
    f = dict(zip(obs_fields(), o.tolist()))
    assert f["blocked_NE"] == 1 and f["blocked_S"] == 1 and f["blocked_N"] == 0
    assert f["uav_E"] == 1 and f["uav_N"] == 0 and f["rep"] == 1.0 and f["energy"] == 1.0
    assert f["progress_N"] == 1 and f["progress_E"] == 0 and f["progress_NE"] == -1
    assert np.isclose(f["dy"], 3 / 7) and np.isclose(f["gy"], 3 / 7)


def test_reward_terms():
    w = BatchWorld([make_spec(obstacles=[(1, 0)], goal=(0, 1), energy=(10.0,))])
    weights = RewardWeights(w_succ=10, w_step=0.1, w_col=1, w_energy=1)
    r = step_reward(w.step(np.array([[1]])), weights)
    assert np.isclose(r[0, 0], -0.1 - 1 - 0.1)
    d0 = geodesic_distance(w)
    info = w.step(np.array([[0]]))
    assert np.isclose(step_reward(info, weights)[0, 0], 10 - 0.1 - 0.1)
    shaped = step_reward(info, RewardWeights(shaping=1.0, gamma=1.0), d0, geodesic_distance(w), 7.0)
    assert shaped[0, 0] > step_reward(info, RewardWeights())[0, 0]

"""Sampling matches Eq. (12); rounds are conflict-free; gating; centralized nearest."""
import numpy as np

from edge_orchestrator.core import dispatch as dp


def test_sampling_frequencies_match_eq12():
    a = np.array([[1.0, 2.0, 3.0, 4.0, 0.0]])
    p = dp.selection_probabilities(a)[0]
    rng = np.random.default_rng(7)
    n = 20000
    counts = np.bincount([dp.sample_conflict_free(a, rng)[0] for _ in range(n)], minlength=5)
    freq = counts / n
    tol = 4 * np.sqrt(p * (1 - p) / n) + 1e-12  # 4 sigma
    assert np.all(np.abs(freq - p) <= tol), (freq, p)
    assert counts[4] == 0


def test_rounds_are_conflict_free_and_seeded():
    rng = np.random.default_rng(1)
    a = rng.random((30, 20))
    a[a < 0.3] = 0.0
    out = dp.sample_conflict_free(a, np.random.default_rng(5))
    taken = out[out != dp.NO_TASK]
    assert len(taken) == len(set(taken.tolist()))
    assert all(a[i, j] > 0 for i, j in enumerate(out) if j != dp.NO_TASK)
    assert len(taken) == 20  # more UAVs than tasks, every task has someone
    np.testing.assert_array_equal(out, dp.sample_conflict_free(a, np.random.default_rng(5)))


def _decide(params, rep, seed):
    cells = np.array([[0, 0], [0, 1]])
    return dp.dispatch_decision(cells, np.ones(2), np.ones(2), np.full(2, 100.0), rep,
                                np.array([[0, 0]]), np.zeros(1), np.ones(1), np.ones(1),
                                np.ones(1, bool), params, np.random.default_rng(seed))


def test_gating_on_excludes_unreliable_off_does_not():
    rep = np.array([0.1, 0.9])  # UAV 0 is nearer but unreliable
    on = dp.DispatchParams(gating=True, rep_threshold=0.3)
    off = dp.DispatchParams(gating=False)
    picks_on = [_decide(on, rep, s)[0] for s in range(200)]
    picks_off = [_decide(off, rep, s)[0] for s in range(200)]
    assert all(p == dp.NO_TASK for p in picks_on)        # gated out
    assert sum(p == 0 for p in picks_off) > 50            # sometimes wins when gating off
    # gating on with both above threshold: rep^gamma favours the reliable one
    a_on = dp.attractiveness(np.ones(1), np.ones((2, 1)), np.array([0.4, 0.9]), np.ones(1),
                             np.ones((2, 1), bool), on)
    a_off = dp.attractiveness(np.ones(1), np.ones((2, 1)), np.array([0.4, 0.9]), np.ones(1),
                              np.ones((2, 1), bool), off)
    assert a_on[0, 0] < a_on[1, 0] and a_off[0, 0] == a_off[1, 0]


def test_centralized_picks_nearest_in_urgency_order():
    cells = np.array([[0, 0], [5, 5], [9, 9]])
    goals = np.array([[8, 8], [1, 1]])
    urg = np.array([0.5, 0.9])  # task 1 first: nearest is UAV 0; then task 0: UAV 2
    out = dp.dispatch_decision(cells, np.ones(3), np.ones(3), np.full(3, 100.0), np.zeros(3),
                               goals, np.zeros(2), urg, np.ones(2), np.ones(2, bool),
                               dp.DispatchParams(), np.random.default_rng(0), mode="centralized")
    np.testing.assert_array_equal(out, [1, dp.NO_TASK, 0])
    # infeasible nearest (low battery) is skipped
    out = dp.dispatch_decision(cells, np.array([0.05, 1, 1]), np.ones(3), np.full(3, 100.0),
                               np.zeros(3), goals[1:], np.zeros(1), urg[1:], np.ones(1),
                               np.ones(1, bool), dp.DispatchParams(), np.random.default_rng(0),
                               mode="centralized")
    np.testing.assert_array_equal(out, [dp.NO_TASK, 0, dp.NO_TASK])


def test_allowed_mask_is_respected():
    cells = np.array([[0, 0]])
    out = dp.dispatch_decision(cells, np.ones(1), np.ones(1), np.full(1, 100.0), np.ones(1),
                               np.array([[1, 1]]), np.zeros(1), np.ones(1), np.ones(1),
                               np.ones(1, bool), dp.DispatchParams(), np.random.default_rng(0),
                               allowed=np.array([[False]]))
    assert out[0] == dp.NO_TASK

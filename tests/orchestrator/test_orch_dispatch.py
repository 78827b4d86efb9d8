"""Sampling matches Eq. (12) as the conditional of the joint pair draw; rounds are
conflict-free; gating; centralized nearest."""
import numpy as np
import pytest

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


def _exact_outcomes(a):
    """Reference: the sequential pair draw written out, {assignment tuple: probability}."""
    out = {}

    def rec(rows, cols, assign, p):
        sub = [(i, j) for i in rows for j in cols if a[i, j] > 0]
        if not sub:
            out[tuple(assign)] = out.get(tuple(assign), 0.0) + p
            return
        s = sum(a[i, j] for i, j in sub)
        for i, j in sub:
            nxt = list(assign)
            nxt[i] = j
            rec(rows - {i}, cols - {j}, nxt, p * a[i, j] / s)

    rec(set(range(a.shape[0])), set(range(a.shape[1])), [dp.NO_TASK] * a.shape[0], 1.0)
    return out


def _within(freq, p, n):
    return abs(freq - p) <= 4 * np.sqrt(p * (1 - p) / n) + 1e-12  # 4 sigma


@pytest.mark.parametrize("a", [np.array([[1.0, 3.0], [0.5, 2.0]]),
                               np.array([[4.0, 1.0], [0.0, 2.0], [1.0, 0.5]])],
                         ids=["2x2", "3x2"])
def test_joint_pair_draw_frequencies(a):
    n, rng = 20000, np.random.default_rng(11)
    first = np.zeros(a.shape)
    outcomes = {}
    for _ in range(n):
        pairs = dp.sample_pairs(a, rng)
        first[pairs[0]] += 1
        out = [dp.NO_TASK] * a.shape[0]
        for i, j in pairs:
            out[i] = j
        outcomes[tuple(out)] = outcomes.get(tuple(out), 0) + 1
    p_first = a / a.sum()  # P(i, j) = P(i) * Pr(T_j | U_i), P(i) ~ row sum
    for (i, j), p in np.ndenumerate(p_first):
        assert _within(first[i, j] / n, p, n), (i, j, first / n, p_first)
    # the task of the first-sent UAV follows Eq. (12) given that UAV
    for i in range(a.shape[0]):
        row = first[i] / first[i].sum()
        q = dp.selection_probabilities(a)[i]
        assert all(_within(row[j], q[j], first[i].sum()) for j in range(a.shape[1])), (row, q)
    exact = _exact_outcomes(a)
    assert set(outcomes) <= set(exact)
    for k, p in exact.items():
        assert _within(outcomes.get(k, 0) / n, p, n), (k, outcomes, exact)


def test_pair_draw_conflict_free_and_deterministic():
    rng = np.random.default_rng(3)
    for n, m in ((5, 12), (12, 5), (8, 8)):
        a = rng.random((n, m))
        a[a < 0.5] = 0.0
        pairs = dp.sample_pairs(a, np.random.default_rng(9))
        rows, cols = [i for i, _ in pairs], [j for _, j in pairs]
        assert len(set(rows)) == len(rows) and len(set(cols)) == len(cols)
        assert all(a[i, j] > 0 for i, j in pairs)
        # maximal: no pair with A > 0 left between an unused UAV and an untaken task
        free_r = np.setdiff1d(np.arange(n), rows)
        free_c = np.setdiff1d(np.arange(m), cols)
        assert not (a[np.ix_(free_r, free_c)] > 0).any()
        assert pairs == dp.sample_pairs(a, np.random.default_rng(9))
        # scale-free: tiny attractiveness (E / A would overflow unscaled) draws the same
        assert pairs == dp.sample_pairs(a * 1e-310, np.random.default_rng(9))
    assert dp.sample_pairs(np.zeros((0, 3)), rng) == []
    assert dp.sample_pairs(np.zeros((2, 2)), rng) == []


def test_reliable_uav_sent_more_often_only_with_gating():
    # two UAVs at the same distance from one task; rep 0.4 vs 0.9 (both above the threshold)
    cells, rep, n = np.array([[4, 5], [6, 5]]), np.array([0.4, 0.9]), 4000
    args = (np.ones(2), np.ones(2), np.full(2, 100.0), rep, np.array([[5, 5]]), np.zeros(1),
            np.ones(1), np.ones(1), np.ones(1, bool))
    for gating, p1 in ((True, 0.9 ** 2 / (0.4 ** 2 + 0.9 ** 2)), (False, 0.5)):
        params = dp.DispatchParams(gating=gating, gamma=2.0, rep_threshold=0.3)
        rng = np.random.default_rng(4)
        picks = np.array([dp.dispatch_decision(cells, *args, params, rng) for _ in range(n)])
        assert np.all((picks == 0).sum(axis=1) == 1)  # the one task always goes to one UAV
        sent1, sent0 = (picks[:, 1] == 0).mean(), (picks[:, 0] == 0).mean()
        assert _within(sent1, p1, n), (gating, sent1, p1)
        if gating:  # the reliable UAV is sent clearly more often
            assert sent1 - sent0 > 8 * np.sqrt(0.25 / n), (sent1, sent0)
        else:       # no rep effect: equally often
            assert abs(sent1 - sent0) <= 8 * np.sqrt(0.25 / n), (sent1, sent0)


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

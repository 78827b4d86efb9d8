"""Statistics against known values."""
import math

import numpy as np
import pytest

from uav_crowd_eval.stats import (betainc, bootstrap_ci, mean_std, permutation_test, summarize, t_cdf,
                                  welch_t_test)


def test_t_cdf_closed_forms():
    for t in (-3.0, -0.5, 0.0, 0.7, 4.0):
        assert t_cdf(t, 1) == pytest.approx(0.5 + math.atan(t) / math.pi, abs=1e-12)  # Cauchy
        assert t_cdf(t, 2) == pytest.approx(0.5 + t / (2 * math.sqrt(2 + t * t)), abs=1e-12)
    assert 2 * (1 - t_cdf(2.228, 10)) == pytest.approx(0.05, abs=2e-4)  # table value t_0.975,10
    assert 2 * (1 - t_cdf(1.959964, 1e7)) == pytest.approx(0.05, abs=1e-5)  # normal limit
    assert betainc(2.0, 3.0, 0.4) == pytest.approx(0.5248, abs=1e-12)  # I_x(2,3) = 6x^2/2 - 8x^3/3 + 3x^4/4 ...


def test_welch_matches_reference():
    # R: t.test(1:5, c(2,4,6,8,10)) -> t = -1.8974, df = 5.8824, p-value = 0.1075
    r = welch_t_test([1, 2, 3, 4, 5], [2, 4, 6, 8, 10])
    assert r["t"] == pytest.approx(-1.897367, abs=1e-5)
    assert r["df"] == pytest.approx(5.882353, abs=1e-5)
    assert r["p"] == pytest.approx(0.1075, abs=1e-4)
    assert welch_t_test([1, 1, 1], [1, 1, 1])["p"] == 1.0
    assert welch_t_test([1, 1, 1], [2, 2, 2])["p"] == 0.0
    assert welch_t_test([1], [2, 3])["p"] is None


def test_bootstrap_and_summary():
    x = np.arange(1.0, 11.0)
    lo, hi = bootstrap_ci(x, seed=7)
    assert (lo, hi) == bootstrap_ci(x, seed=7)  # seeded
    assert lo < 5.5 < hi and 3.5 < lo and hi < 7.5
    assert bootstrap_ci([2.0] * 5) == (2.0, 2.0)
    assert mean_std([1.0, 3.0]) == (2.0, pytest.approx(math.sqrt(2.0)))
    s = summarize([1.0, None, 3.0])
    assert s["n"] == 2 and s["mean"] == 2.0
    assert summarize([None, None]) == {"mean": None, "std": None, "ci_low": None, "ci_high": None, "n": 0}


def test_permutation_test():
    # 3 vs 3, fully separated: exact two-sided p = 2 / C(6, 3) = 0.1
    assert permutation_test([1, 2, 3], [10, 11, 12], n_perm=20000, seed=1) == pytest.approx(0.1, abs=0.01)
    assert permutation_test([1, 2, 3], [1, 2, 3], seed=1) == 1.0

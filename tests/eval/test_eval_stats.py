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


def test_wilcoxon_exact_against_hand_counts():
    from uav_crowd_eval.stats import wilcoxon_signed_rank
    # all 5 positive: W+ = 15, only 1 of 2^5 sign patterns reaches it: p = 2 / 32
    r = wilcoxon_signed_rank([1, 2, 3, 4, 5], [0] * 5)
    assert (r["w_plus"], r["n"], r["method"]) == (15.0, 5, "exact") and r["p"] == pytest.approx(2 / 32)
    # one negative (rank 1): W+ = 14, reached by {all} and {2, 3, 4, 5}: p = 2 * 2 / 32
    assert wilcoxon_signed_rank([-1, 2, 3, 4, 5], [0] * 5)["p"] == pytest.approx(4 / 32)
    # zeros are dropped (Wilcoxon's rule): the same test as above
    assert wilcoxon_signed_rank([0, 0, 1, 2, 3, 4, 5], [0] * 7)["p"] == pytest.approx(2 / 32)
    # ties share mean ranks (1.5, 1.5, 3.5, 3.5, 5): W+ = 11.5; W- <= 3.5 for 6 of 32 patterns
    r = wilcoxon_signed_rank([1, 1, 2, -2, 3], [0] * 5)
    assert r["w_plus"] == 11.5 and r["p"] == pytest.approx(2 * 6 / 32)
    assert wilcoxon_signed_rank([1, 2], [1, 2]) == {"w_plus": 0.0, "n": 0, "p": 1.0, "method": None}
    with pytest.raises(ValueError, match="x has 2 values, y has 1"):
        wilcoxon_signed_rank([1, 2], [1])


def test_wilcoxon_normal_approximation_with_ties():
    from uav_crowd_eval.stats import wilcoxon_signed_rank
    # the same tied sample by the normal approximation: var = 5*6*11/24 - (6 + 6)/48 = 13.5
    z = (11.5 - 7.5) / math.sqrt(13.5)
    r = wilcoxon_signed_rank([1, 1, 2, -2, 3], [0] * 5, exact_max=0)
    assert r["method"] == "normal" and r["p"] == pytest.approx(math.erfc(z / math.sqrt(2)), abs=1e-12)
    # 1..30 all positive: W+ = 465, mean 232.5, var 30*31*61/24 = 2363.75 -> z = 4.7822
    r = wilcoxon_signed_rank(np.arange(1, 31), np.zeros(30))
    assert r["method"] == "normal" and r["p"] == pytest.approx(1.734e-6, rel=1e-3)
    # the exact and the normal p agree roughly at the switch-over size
    d = np.linspace(-1, 3, 25)
    exact, normal = (wilcoxon_signed_rank(d, np.zeros(25), exact_max=k)["p"] for k in (25, 0))
    assert exact == pytest.approx(normal, abs=0.01)


def test_holm_against_hand_values():
    from uav_crowd_eval.stats import holm
    # m = 4 (None not counted): sorted 0.01 * 4, 0.03 * 3, max(0.04 * 2, 0.09), 0.5 * 1
    assert holm([0.01, None, 0.04, 0.03, 0.5]) == pytest.approx([0.04, None, 0.09, 0.09, 0.5])
    assert holm([0.2, 0.9]) == pytest.approx([0.4, 0.9])
    assert holm([0.6, 0.6, 0.6]) == [1.0, 1.0, 1.0]   # capped at 1
    assert holm([]) == [] and holm([None]) == [None]
    with pytest.raises(ValueError, match=r"pvalues\[0\]"):
        holm([1.5])


def test_paired_test_finds_a_small_shift_an_unpaired_test_misses():
    from uav_crowd_eval.stats import (paired_bootstrap_ci, paired_permutation_test, permutation_test,
                                      wilcoxon_signed_rank)
    rng = np.random.default_rng(3)
    base = rng.normal(0, 5, 40)                 # episodes differ a lot from one another
    x = base + 0.1 + rng.normal(0, 0.02, 40)    # the same episodes, 0.1 better each
    assert permutation_test(x, base, seed=1) > 0.5 and welch_t_test(x, base)["p"] > 0.5
    assert paired_permutation_test(x, base, seed=1) < 0.01
    assert wilcoxon_signed_rank(x, base)["p"] < 1e-6
    lo, hi = paired_bootstrap_ci(x, base, seed=2)
    assert lo < 0.1 < hi and hi - lo < 0.03 and (lo, hi) == paired_bootstrap_ci(x, base, seed=2)
    assert paired_bootstrap_ci([3.0, 4.0], [1.0, 2.0]) == (2.0, 2.0)


def test_paired_permutation_is_exact_for_few_pairs():
    from uav_crowd_eval.stats import paired_permutation_test
    # 5 positive differences: only all-plus and all-minus reach |mean| = 3, so p = 2 / 32
    assert paired_permutation_test([1, 2, 3, 4, 5], [0] * 5, n_perm=100) == pytest.approx(2 / 32)
    # d = 1, 1, 1, 3: |sum| = 6 only when every sign agrees, 2 of the 16 patterns
    assert paired_permutation_test([1, 1, 1, 3], [0] * 4, n_perm=100) == pytest.approx(2 / 16)
    assert paired_permutation_test([0, 0], [0, 0]) == 1.0
    # above 2^n > n_perm: seeded draws, close to the exact 2 / 2^12
    assert paired_permutation_test(np.arange(1, 13), np.zeros(12), n_perm=2000, seed=5) < 0.005


def test_paired_tests_refuse_a_missing_value():
    from uav_crowd_eval.stats import paired_bootstrap_ci, paired_permutation_test, wilcoxon_signed_rank
    for test, name in ((paired_permutation_test, "paired test"), (paired_bootstrap_ci, "paired bootstrap"),
                       (wilcoxon_signed_rank, "Wilcoxon")):
        with pytest.raises(ValueError, match=f"{name}: a pair holds None"):
            test([1.0, None, 3.0], [1.0, 2.0, None])
        with pytest.raises(ValueError, match=f"{name}: x has 2 values, y has 3"):
            test([1.0, 2.0], [1.0, 2.0, 3.0])

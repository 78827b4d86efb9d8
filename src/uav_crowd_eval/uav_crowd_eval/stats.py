"""Summary statistics over evaluation episodes: mean, std, seeded bootstrap CI, Welch's t-test,
a permutation test; for paired runs (common random numbers) a sign-flip permutation test, the
Wilcoxon signed-rank test and a paired-bootstrap CI of the mean difference; Holm's step-down
correction. Pure numpy + math (scipy is not in the venv)."""
from __future__ import annotations

import math

import numpy as np

N_BOOT = 2000
N_PERM = 2000


def _arr(x) -> np.ndarray:
    a = np.asarray([v for v in x if v is not None], dtype=np.float64)
    if not np.all(np.isfinite(a)):
        raise ValueError("x: values must be finite")
    return a


def mean_std(x) -> tuple:
    """(mean, sample std with ddof=1; 0 for a single value). Empty -> (nan, nan)."""
    a = _arr(x)
    if a.size == 0:
        return math.nan, math.nan
    return float(a.mean()), float(a.std(ddof=1)) if a.size > 1 else 0.0


def bootstrap_ci(x, level: float = 0.95, n_boot: int = N_BOOT, seed: int = 0) -> tuple:
    """Percentile bootstrap CI of the mean: resample episodes with replacement (seeded)."""
    if not 0 < level < 1:
        raise ValueError(f"level: must be in (0, 1), got {level!r}")
    a = _arr(x)
    if a.size == 0:
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    means = a[rng.integers(0, a.size, size=(n_boot, a.size))].mean(axis=1)
    lo, hi = np.quantile(means, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


def summarize(x, seed: int = 0) -> dict:
    """{mean, std, ci_low, ci_high, n}; None entries (not applicable) are left out, and a
    metric with no applicable value gives None statistics and n = 0."""
    a = _arr(x)
    if a.size == 0:
        return {"mean": None, "std": None, "ci_low": None, "ci_high": None, "n": 0}
    m, s = mean_std(a)
    lo, hi = bootstrap_ci(a, seed=seed)
    return {"mean": m, "std": s, "ci_low": lo, "ci_high": hi, "n": int(a.size)}


def _betacf(a: float, b: float, x: float) -> float:
    """Continued fraction of the regularized incomplete beta (modified Lentz)."""
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 500):
        for num in (m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
                    -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))):
            d = 1.0 + num * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + num / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1.0) < 1e-14:
            break
    return h


def betainc(a: float, b: float, x: float) -> float:
    """Regularized incomplete beta I_x(a, b) for a, b > 0, 0 <= x <= 1."""
    if not 0.0 <= x <= 1.0:
        raise ValueError(f"x: must be in [0, 1], got {x!r}")
    if x in (0.0, 1.0):
        return x
    lbt = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    if x < (a + 1.0) / (a + b + 2.0):
        return math.exp(lbt) * _betacf(a, b, x) / a
    return 1.0 - math.exp(lbt) * _betacf(b, a, 1.0 - x) / b


def t_cdf(t: float, df: float) -> float:
    """Student t CDF with df > 0 degrees of freedom."""
    if df <= 0:
        raise ValueError(f"df: must be > 0, got {df!r}")
    tail = 0.5 * betainc(df / 2.0, 0.5, df / (df + t * t))
    return 1.0 - tail if t > 0 else tail


def welch_t_test(x, y) -> dict:
    """Welch's unequal-variance t-test, two-sided: {t, df, p}. Both samples constant: p = 1
    if the means are equal, else 0. Fewer than 2 values in a sample: p = None."""
    a, b = _arr(x), _arr(y)
    if a.size < 2 or b.size < 2:
        return {"t": None, "df": None, "p": None}
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    diff = a.mean() - b.mean()
    if va + vb == 0:
        return {"t": None, "df": None, "p": 1.0 if diff == 0 else 0.0}
    t = diff / math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va ** 2 / (a.size - 1) + vb ** 2 / (b.size - 1))
    p = 2.0 * min(t_cdf(t, df), 1.0 - t_cdf(t, df))
    return {"t": float(t), "df": float(df), "p": float(min(max(p, 0.0), 1.0))}


def permutation_test(x, y, n_perm: int = N_PERM, seed: int = 0) -> float:
    """Two-sided permutation test of the difference in means (seeded; (k + 1) / (n + 1))."""
    a, b = _arr(x), _arr(y)
    if a.size == 0 or b.size == 0:
        return math.nan
    pooled = np.concatenate([a, b])
    observed = abs(a.mean() - b.mean())
    rng = np.random.default_rng(seed)
    idx = np.argsort(rng.random((n_perm, pooled.size)), axis=1)
    perm = pooled[idx]
    diffs = np.abs(perm[:, :a.size].mean(axis=1) - perm[:, a.size:].mean(axis=1))
    k = int(np.sum(diffs >= observed - 1e-12))
    return (k + 1) / (n_perm + 1)


def _differences(x, y, test: str) -> np.ndarray:
    """x - y for paired samples: as many values each and no None (dropping one would shift
    every later pair)."""
    if any(v is None for v in x) or any(v is None for v in y):
        raise ValueError(f"{test}: a pair holds None; pair only units where both values apply")
    a, b = _arr(x), _arr(y)
    if a.size != b.size:
        raise ValueError(f"{test}: x has {a.size} values, y has {b.size}")
    return a - b


def paired_permutation_test(x, y, n_perm: int = N_PERM, seed: int = 0) -> float:
    """Two-sided paired (sign-flip) permutation test of mean(x - y) = 0, for runs that share
    random numbers pairwise (same seed, same episode). Exact (every sign pattern) where the
    2^n patterns are no more than n_perm draws, else n_perm seeded draws, (k + 1) / (n + 1)."""
    d = _differences(x, y, "paired test")
    if d.size == 0:
        return math.nan
    if not np.any(d):   # every sign pattern gives the observed 0
        return 1.0
    observed = abs(d.mean())
    if 2 ** d.size <= n_perm:
        patterns = (np.arange(2 ** d.size)[:, None] >> np.arange(d.size)) & 1
        signs = np.where(patterns == 1, -1.0, 1.0)
        return float(np.mean(np.abs((signs * d).mean(axis=1)) >= observed - 1e-12))
    signs = np.where(np.random.default_rng(seed).random((n_perm, d.size)) < 0.5, -1.0, 1.0)
    k = int(np.sum(np.abs((signs * d).mean(axis=1)) >= observed - 1e-12))
    return (k + 1) / (n_perm + 1)


def paired_bootstrap_ci(x, y, level: float = 0.95, n_boot: int = N_BOOT, seed: int = 0) -> tuple:
    """Percentile bootstrap CI of mean(x - y): resample the paired units (x_i, y_i) together."""
    return bootstrap_ci(_differences(x, y, "paired bootstrap"), level, n_boot, seed)


def bootstrap_diff_ci(x, y, level: float = 0.95, n_boot: int = N_BOOT, seed: int = 0) -> tuple:
    """Percentile bootstrap CI of mean(x) - mean(y) for independent samples (each resampled
    on its own, seeded): the unpaired counterpart of paired_bootstrap_ci."""
    a, b = _arr(x), _arr(y)
    if a.size == 0 or b.size == 0:
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    d = (a[rng.integers(0, a.size, size=(n_boot, a.size))].mean(axis=1)
         - b[rng.integers(0, b.size, size=(n_boot, b.size))].mean(axis=1))
    lo, hi = np.quantile(d, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


def _normal_sf(z: float) -> float:
    return 0.5 * math.erfc(z / math.sqrt(2.0))


def _ranks(a: np.ndarray) -> np.ndarray:
    """Ranks 1..n of a, ties sharing their mean rank."""
    order = np.argsort(a, kind="stable")
    ranks = np.empty(a.size)
    s = a[order]
    i = 0
    while i < a.size:
        j = i
        while j + 1 < a.size and s[j + 1] == s[i]:
            j += 1
        ranks[order[i:j + 1]] = (i + j) / 2.0 + 1.0
        i = j + 1
    return ranks


WILCOXON_EXACT_MAX = 25   # up to this many non-zero differences: the exact null distribution


def wilcoxon_signed_rank(x, y, exact_max: int = WILCOXON_EXACT_MAX) -> dict:
    """Two-sided Wilcoxon signed-rank test of the paired differences d = x - y.

    Zero differences are dropped (Wilcoxon's rule), tied |d| share their mean rank. With at most
    exact_max non-zero differences the p-value is exact: the null distribution of W+ over all
    2^n sign assignments of the (tied) ranks, counted on doubled ranks so that half ranks stay
    integers. Above it, the normal approximation with the tie correction of the variance,
    n(n+1)(2n+1)/24 - sum(t^3 - t)/48, no continuity correction.
    Returns {w_plus, n (non-zero pairs), p, method ("exact" | "normal" | None)}; no non-zero
    difference: p = 1."""
    d = _differences(x, y, "Wilcoxon")
    d = d[np.abs(d) > 1e-12]
    n = int(d.size)
    if n == 0:
        return {"w_plus": 0.0, "n": 0, "p": 1.0, "method": None}
    r = _ranks(np.abs(d))
    w_plus = float(r[d > 0].sum())
    if n <= exact_max:
        twice = np.rint(2 * r).astype(np.int64)
        counts = np.zeros(int(twice.sum()) + 1)
        counts[0] = 1.0
        for k in twice:   # each rank is in W+ or not: the distribution of 2 W+
            counts[k:] = counts[k:] + counts[:-k]
        counts /= counts.sum()
        w2 = int(round(2 * w_plus))
        p = 2.0 * min(counts[:w2 + 1].sum(), counts[w2:].sum())
        return {"w_plus": w_plus, "n": n, "p": float(min(p, 1.0)), "method": "exact"}
    _, t = np.unique(np.abs(d), return_counts=True)
    var = n * (n + 1) * (2 * n + 1) / 24.0 - float(np.sum(t ** 3 - t)) / 48.0
    z = (w_plus - n * (n + 1) / 4.0) / math.sqrt(var) if var > 0 else 0.0
    return {"w_plus": w_plus, "n": n, "p": float(min(2.0 * _normal_sf(abs(z)), 1.0)), "method": "normal"}


def holm(pvalues) -> list:
    """Holm's step-down adjustment of a family of p-values, in the given order; None entries
    (no test) are passed through and are not counted in the family's size m."""
    idx = [i for i, p in enumerate(pvalues) if p is not None]
    m = len(idx)
    out = list(pvalues)
    running = 0.0
    for rank, i in enumerate(sorted(idx, key=lambda i: pvalues[i])):
        p = float(pvalues[i])
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"pvalues[{i}]: must be in [0, 1], got {p!r}")
        running = max(running, min(1.0, (m - rank) * p))
        out[i] = running
    return out

"""Paired statistics for the within-subjects experiment (paper sec. 6; SPEC 5).

Every (pilot, seed) of a density flies the same seeded forest with both methods, so the
comparison is paired: per pair, difference = trust-aware - trust-unaware.

- Paired t-test: t = mean(d) / (sd(d) / sqrt(n)), df = n - 1, two-sided. The Student-t tail
  comes from scipy when it is importable, else from our own regularised incomplete beta
  (continued fraction, Numerical Recipes 6.4); both agree to ~1e-12.
- Wilcoxon signed-rank: always our own implementation, on purpose. Zeros are dropped
  ("wilcox" method). For n <= 50 the p-value is EXACT, from the permutation distribution of
  W+ conditional on the observed (mid)ranks, so ties are handled exactly: scipy 1.10's "exact"
  mode truncates tied midranks to integers, and integer metrics (number of inputs) tie often.
  For n > 50: normal approximation with the tie-corrected variance, no continuity correction
  (the same formula as scipy's "approx" mode).
- Bootstrap: percentile bootstrap of the mean paired difference and of the relative change
  100 (mean aware - mean unaware) / |mean unaware|, resampling the pairs with replacement
  (BOOTSTRAP_RESAMPLES resamples, numpy's PCG64 seeded with BOOTSTRAP_SEED on every call, so
  the report is deterministic).
Standard library + numpy only (scipy optional).
"""
import math

import numpy as np

_SCIPY = None  # (scipy.stats module or False, version); imported lazily: it costs ~1 s


def _scipyStats():
    """scipy.stats if importable (optional: only the Student-t distribution is taken from it)."""
    global _SCIPY
    if _SCIPY is None:
        try:
            import scipy
            import scipy.stats

            _SCIPY = (scipy.stats, scipy.__version__)
        except ImportError:  # depends on the machine
            _SCIPY = (False, None)
    return _SCIPY[0] or None


# Exact Wilcoxon up to this many non-zero differences (2^n sign patterns counted by DP).
WILCOXON_EXACT_MAX_N = 50
BOOTSTRAP_RESAMPLES = 10000
BOOTSTRAP_SEED = 876
_BOOTSTRAP_CHUNK_VALUES = 2_000_000  # resample indices drawn per chunk (bounds the memory)


def backendDescription():
    """One line saying where the distributions come from (goes into the report)."""
    t_src = f"scipy {_SCIPY[1]}" if _scipyStats() is not None else "own incomplete beta"
    return (f"paired t-test: Student-t tail from {t_src}; Wilcoxon signed-rank: own exact "
            f"conditional distribution for n <= {WILCOXON_EXACT_MAX_N} (ties exact, zeros "
            f"dropped), tie-corrected normal approximation above; bootstrap: percentile, "
            f"{BOOTSTRAP_RESAMPLES} resamples of the pairs, seed {BOOTSTRAP_SEED}")


# ---- Student t distribution ------------------------------------------------------------------


def _betacf(a, b, x):
    """Continued fraction of the incomplete beta function (modified Lentz)."""
    tiny = 1e-300
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c = 1.0
    d = 1.0 - qab * x / qap
    if abs(d) < tiny:
        d = tiny
    d = 1.0 / d
    h = d
    for m in range(1, 400):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = tiny if abs(d) < tiny else d
        c = 1.0 + aa / c
        c = tiny if abs(c) < tiny else c
        d = 1.0 / d
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = tiny if abs(d) < tiny else d
        c = 1.0 + aa / c
        c = tiny if abs(c) < tiny else c
        d = 1.0 / d
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < 1e-15:
            break
    return h


def regularizedIncompleteBeta(a, b, x):
    """I_x(a, b) for a, b > 0, x in [0, 1]."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    log_front = (math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) +
                 b * math.log1p(-x))
    front = math.exp(log_front)
    # The continued fraction converges fast for x < (a+1)/(a+b+2); use the symmetry otherwise.
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _betacf(a, b, x) / a
    return 1.0 - front * _betacf(b, a, 1.0 - x) / b


def studentTTwoSidedP(t, df, use_scipy=True):
    """Two-sided tail P(|T_df| >= |t|)."""
    if math.isinf(t):
        return 0.0
    if use_scipy and _scipyStats() is not None:
        return float(2.0 * _scipyStats().t.sf(abs(t), df))
    # P(|T| >= t) = I_{df/(df+t^2)}(df/2, 1/2)
    return regularizedIncompleteBeta(0.5 * df, 0.5, df / (df + t * t))


def studentTQuantile(p, df, use_scipy=True):
    """Quantile t_p of Student-t with df degrees of freedom, p in (0.5, 1)."""
    if use_scipy and _scipyStats() is not None:
        return float(_scipyStats().t.ppf(p, df))
    target = 2.0 * (1.0 - p)  # two-sided tail at the quantile
    lo, hi = 0.0, 1.0
    while studentTTwoSidedP(hi, df, use_scipy=False) > target:
        hi *= 2.0
    for _ in range(200):  # bisection: the tail is monotone in t
        mid = 0.5 * (lo + hi)
        if studentTTwoSidedP(mid, df, use_scipy=False) > target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def normalTwoSidedP(z):
    return math.erfc(abs(z) / math.sqrt(2.0))


# ---- tests -----------------------------------------------------------------------------------


def pairedTTest(d, use_scipy=True):
    """Paired t-test on differences d. Returns (t, p, df); NaNs when undefined (n < 2)."""
    d = np.asarray(d, dtype=float)
    n = d.size
    if n < 2:
        return math.nan, math.nan, max(n - 1, 0)
    mean = float(d.mean())
    sd = float(d.std(ddof=1))
    if sd == 0.0:
        # Constant differences: no spread to test against.
        if mean == 0.0:
            return math.nan, 1.0, n - 1
        return math.copysign(math.inf, mean), 0.0, n - 1
    t = mean / (sd / math.sqrt(n))
    return t, studentTTwoSidedP(t, n - 1, use_scipy), n - 1


def _rankdata(values):
    """Average (mid) ranks, 1-based, like scipy.stats.rankdata(method='average')."""
    values = np.asarray(values, dtype=float)
    order = np.argsort(values, kind="mergesort")
    ranks = np.empty(values.size)
    i = 0
    while i < values.size:
        j = i
        while j + 1 < values.size and values[order[j + 1]] == values[order[i]]:
            j += 1
        ranks[order[i:j + 1]] = 0.5 * (i + j) + 1.0
        i = j + 1
    return ranks


def wilcoxonSignedRank(d):
    """Two-sided Wilcoxon signed-rank test on differences d.

    Returns (W, p, n_used, method) with W = min(W+, W-), n_used the non-zero differences and
    method "exact" or "normal". (nan, nan, 0, "none") when every difference is zero.
    """
    d = np.asarray(d, dtype=float)
    d = d[d != 0.0]
    n = d.size
    if n == 0:
        return math.nan, math.nan, 0, "none"
    ranks = _rankdata(np.abs(d))
    w_plus = float(ranks[d > 0].sum())
    w_minus = float(ranks[d < 0].sum())
    w = min(w_plus, w_minus)
    if n <= WILCOXON_EXACT_MAX_N:
        # Under H0 every sign pattern is equally likely. Midranks are multiples of 1/2, so
        # doubled ranks are integers and a DP over sums counts the 2^n patterns exactly.
        r2 = np.rint(2.0 * ranks).astype(np.int64)
        total = int(r2.sum())
        counts = np.zeros(total + 1)
        counts[0] = 1.0
        for r in r2:
            shifted = np.zeros_like(counts)
            shifted[r:] = counts[:total + 1 - r]
            counts = counts + shifted
        pmf = counts / counts.sum()
        k = int(round(2.0 * w_plus))
        p_low = float(pmf[:k + 1].sum())
        p_high = float(pmf[k:].sum())
        return w, min(1.0, 2.0 * min(p_low, p_high)), n, "exact"
    mean = n * (n + 1) / 4.0
    var = n * (n + 1) * (2 * n + 1) / 24.0
    _, tie_counts = np.unique(ranks, return_counts=True)
    var -= float((tie_counts * (tie_counts**2 - 1)).sum()) / 48.0
    z = (w - mean) / math.sqrt(var)
    return w, normalTwoSidedP(z), n, "normal"


# ---- bootstrap -------------------------------------------------------------------------------


def bootstrapPaired(aware, unaware, confidence=0.95, resamples=BOOTSTRAP_RESAMPLES,
                    seed=BOOTSTRAP_SEED):
    """Percentile bootstrap CIs of the mean paired difference and of the relative change.

    aware, unaware: equally long finite arrays (pair i = aware[i], unaware[i]). Each resample
    draws n pairs with replacement; its statistics are mean(aware - unaware) and
    100 (mean aware - mean unaware) / |mean unaware|. The CI is the (1 - confidence)/2 and
    (1 + confidence)/2 quantiles (linear interpolation) of the resampled statistics.
    Returns (diff_low, diff_high, rel_low_pct, rel_high_pct); NaN when n = 0, and NaN for the
    relative change when some resample has mean unaware = 0.
    """
    a = np.asarray(aware, dtype=float)
    u = np.asarray(unaware, dtype=float)
    n = a.size
    if n == 0 or u.size != n:
        return math.nan, math.nan, math.nan, math.nan
    d = a - u
    rng = np.random.default_rng(seed)
    diff_means = np.empty(resamples)
    unaware_means = np.empty(resamples)
    chunk = max(1, _BOOTSTRAP_CHUNK_VALUES // n)
    for start in range(0, resamples, chunk):
        stop = min(resamples, start + chunk)
        idx = rng.integers(0, n, size=(stop - start, n))
        diff_means[start:stop] = d[idx].mean(axis=1)
        unaware_means[start:stop] = u[idx].mean(axis=1)
    q = [50.0 * (1.0 - confidence), 50.0 * (1.0 + confidence)]
    diff_low, diff_high = (float(v) for v in np.percentile(diff_means, q))
    if np.any(unaware_means == 0.0):
        return diff_low, diff_high, math.nan, math.nan
    rel = 100.0 * diff_means / np.abs(unaware_means)
    rel_low, rel_high = (float(v) for v in np.percentile(rel, q))
    return diff_low, diff_high, rel_low, rel_high


def meanStd(values):
    """(mean, sample std with ddof = 1, n) over the finite values; NaN std when n < 2."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return math.nan, math.nan, 0
    std = float(v.std(ddof=1)) if v.size > 1 else math.nan
    return float(v.mean()), std, int(v.size)


def pairedSummary(aware, unaware, confidence=0.95, use_scipy=True):
    """Paired comparison of two equally long value lists (same pair order).

    Pairs where either value is non-finite are dropped. Difference = aware - unaware.
    Returns a dict with n, mean_unaware, mean_aware, mean_diff, ci_low, ci_high (Student t),
    boot_low, boot_high (bootstrap CI of the mean difference), boot_rel_low_pct,
    boot_rel_high_pct (bootstrap CI of the relative change in %), t, t_p, wilcoxon_w,
    wilcoxon_p, wilcoxon_method.
    """
    a = np.asarray(aware, dtype=float)
    u = np.asarray(unaware, dtype=float)
    keep = np.isfinite(a) & np.isfinite(u)
    a, u = a[keep], u[keep]
    d = a - u
    n = int(d.size)
    out = {
        "n": n,
        "mean_unaware": float(u.mean()) if n else math.nan,
        "mean_aware": float(a.mean()) if n else math.nan,
        "mean_diff": float(d.mean()) if n else math.nan,
        "ci_low": math.nan,
        "ci_high": math.nan,
    }
    t, t_p, df = pairedTTest(d, use_scipy)
    if n >= 2:
        half = studentTQuantile(0.5 + 0.5 * confidence, df, use_scipy) * float(
            d.std(ddof=1)) / math.sqrt(n)
        out["ci_low"] = out["mean_diff"] - half
        out["ci_high"] = out["mean_diff"] + half
    boot = bootstrapPaired(a, u, confidence)
    out.update(zip(("boot_low", "boot_high", "boot_rel_low_pct", "boot_rel_high_pct"), boot))
    w, w_p, _, w_method = wilcoxonSignedRank(d)
    out.update({"t": t, "t_p": t_p, "wilcoxon_w": w, "wilcoxon_p": w_p,
                "wilcoxon_method": w_method})
    return out

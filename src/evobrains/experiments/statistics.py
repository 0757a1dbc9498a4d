"""The statistics the claims use, small and checked by hand: one-sided tests across units
(Mann-Whitney U for independent seeds, Wilcoxon signed-rank for paired ones), effect sizes
and bootstrap intervals beside them, an exact binomial interval for a share of units, and
how many units a test would need to show a measured difference.

Every random draw here is seeded by the values themselves (or by an explicit generator), so
the same measurements always give the same numbers.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = [
    "mann_whitney_greater",
    "wilcoxon_greater",
    "bootstrap_ci",
    "clopper_pearson",
    "effect_size",
    "seeds_for_power",
    "POWER_GRID",
]


def mann_whitney_greater(a: Sequence[float], b: Sequence[float]) -> dict[str, float]:
    """Is A stochastically greater than B? U statistic, one- and two-sided p-values.

    With fewer than two values on a side no test is possible: p-values are NaN.
    """
    from scipy import stats

    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    out = {
        "n_a": int(a.size),
        "n_b": int(b.size),
        "mean_a": float(a.mean()) if a.size else float("nan"),
        "mean_b": float(b.mean()) if b.size else float("nan"),
    }
    if a.size < 2 or b.size < 2 or (np.ptp(np.concatenate([a, b])) == 0):
        out.update(u=float("nan"), p_greater=float("nan"), p_two_sided=float("nan"))
        return out
    one = stats.mannwhitneyu(a, b, alternative="greater")
    two = stats.mannwhitneyu(a, b, alternative="two-sided")
    out.update(u=float(one.statistic), p_greater=float(one.pvalue), p_two_sided=float(two.pvalue))
    return out


def bootstrap_ci(
    values: Sequence[float],
    rng: np.random.Generator,
    *,
    other: Sequence[float] | None = None,
    n_boot: int = 4000,
    level: float = 0.95,
) -> dict[str, float]:
    """Percentile bootstrap interval of mean(values) (or mean(values) - mean(other))."""
    a = np.asarray(values, dtype=np.float64)
    b = None if other is None else np.asarray(other, dtype=np.float64)
    est = a.mean() - (b.mean() if b is not None else 0.0)
    if a.size < 2 or (b is not None and b.size < 2):
        return {"estimate": float(est), "low": float("nan"), "high": float("nan")}
    ia = rng.integers(0, a.size, size=(n_boot, a.size))
    boots = a[ia].mean(axis=1)
    if b is not None:
        ib = rng.integers(0, b.size, size=(n_boot, b.size))
        boots = boots - b[ib].mean(axis=1)
    lo, hi = np.quantile(boots, [(1 - level) / 2, 1 - (1 - level) / 2])
    return {"estimate": float(est), "low": float(lo), "high": float(hi)}


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact binomial interval of a share k / n."""
    from scipy import stats

    if n == 0:
        return float("nan"), float("nan")
    a = (1 - level) / 2
    lo = 0.0 if k == 0 else float(stats.beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(1 - a, k + 1, n - k))
    return lo, hi


def effect_size(a: np.ndarray, b: np.ndarray, *, n_boot: int = 4000) -> dict[str, float]:
    """The common-language effect size P(A > B) + P(A = B) / 2 (Vargha-Delaney A) and a
    percentile bootstrap 95 % interval of mean(A) - mean(B); its generator is seeded by the
    values themselves, so the same data give the same interval."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.size == 0 or b.size == 0:
        return {
            "a12": float("nan"),
            "diff": float("nan"),
            "low": float("nan"),
            "high": float("nan"),
        }
    a12 = float(
        ((a[:, None] > b[None]).sum() + 0.5 * (a[:, None] == b[None]).sum()) / a.size / b.size
    )
    words = np.frombuffer(np.concatenate([a, b]).tobytes(), dtype=np.uint32)
    rng = np.random.default_rng(np.random.SeedSequence(words.tolist()))
    ci = bootstrap_ci(a, rng, other=b, n_boot=n_boot)
    return {"a12": a12, "diff": ci["estimate"], "low": ci["low"], "high": ci["high"]}


POWER_GRID = (5, 10, 15, 20, 30, 40, 60, 80, 100, 150, 200)


def _mw_p_greater(ca: np.ndarray, cb: np.ndarray) -> np.ndarray:
    """One-sided Mann-Whitney p (A > B) per row, from each row's counts of each distinct
    value ((rows, K), values in ascending order): the normal approximation with the tie
    correction and a continuity correction, as scipy's 'asymptotic' method computes it."""
    from scipy import stats

    na, nb = ca.sum(axis=1), cb.sum(axis=1)
    c = ca + cb
    below = np.cumsum(c, axis=1) - c  # values smaller than each distinct value
    rank_sum = (ca * (below + (c + 1) / 2)).sum(axis=1)
    u = rank_sum - na * (na + 1) / 2
    n = na + nb
    ties = (c**3 - c).sum(axis=1)
    sd = np.sqrt(na * nb / 12 * ((n + 1) - ties / (n * (n - 1))))
    with np.errstate(invalid="ignore", divide="ignore"):
        z = (u - na * nb / 2 - 0.5) / sd
    return np.where(sd > 0, stats.norm.sf(z), 1.0)


def seeds_for_power(
    a: np.ndarray, b: np.ndarray, *, alpha: float, power: float = 0.8, sims: int = 2000
) -> int | None:
    """The fewest units per side (of :data:`POWER_GRID`) at which a one-sided Mann-Whitney
    test at ``alpha`` would show A > B with probability ``power``, if A and B were drawn
    from the values measured (a bootstrap of each side; the test's normal approximation with
    the tie correction). None when even the largest would not: the difference measured, if
    real, is too small to decide with that many units. Seeded by the values themselves."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.size < 2 or b.size < 2 or np.ptp(np.concatenate([a, b])) == 0:
        return None
    values = np.unique(np.concatenate([a, b]))
    ia, ib = np.searchsorted(values, a), np.searchsorted(values, b)
    words = np.frombuffer(np.concatenate([a, b]).tobytes(), dtype=np.uint32)
    rng = np.random.default_rng(np.random.SeedSequence([*words.tolist(), 0x50]))
    for n in POWER_GRID:
        # a draw's counts of each distinct value, for both sides at once
        da = ia[rng.integers(0, a.size, (sims, n))]
        db = ib[rng.integers(0, b.size, (sims, n))]
        ca = np.stack([np.bincount(r, minlength=values.size) for r in da])
        cb = np.stack([np.bincount(r, minlength=values.size) for r in db])
        if np.mean(_mw_p_greater(ca, cb) < alpha) >= power:
            return n
    return None


def wilcoxon_greater(a: np.ndarray, b: np.ndarray) -> float:
    from scipy import stats

    if a.size != b.size or a.size < 2 or np.all(a == b):
        return float("nan")
    return float(stats.wilcoxon(a, b, alternative="greater").pvalue)

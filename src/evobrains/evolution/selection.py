"""Selection schemes: GAOT's normalized geometric ranking and fitness-proportional by range."""

from __future__ import annotations

import numpy as np

__all__ = ["norm_geom_probabilities", "norm_geom_select", "range_proportional_probabilities"]


def norm_geom_probabilities(fitness: np.ndarray, q: float) -> np.ndarray:
    """P(row) = q' (1-q)^(rank-1), q' = q / (1 - (1-q)^N), rank 1 = best.

    Ties: a stable ascending sort ranks the earlier of equal rows as the worse, as GAOT's
    ``sort`` does.
    """
    f = np.asarray(fitness, dtype=np.float64)
    if not 0.0 < q < 1.0:
        raise ValueError(f"q: got {q}; allowed: a number in (0, 1)")
    n = f.size
    order = np.argsort(f, kind="stable")  # ascending: order[-1] is the best
    rank = np.empty(n, dtype=np.int64)
    rank[order] = n - np.arange(n)  # best -> 1
    qprime = q / (1.0 - (1.0 - q) ** n)
    return qprime * (1.0 - q) ** (rank - 1)


def norm_geom_select(
    fitness: np.ndarray, q: float, rng: np.random.Generator, n: int | None = None
) -> np.ndarray:
    """Indices of ``n`` (default N) rows drawn independently, with replacement."""
    p = norm_geom_probabilities(fitness, q)
    n = p.size if n is None else n
    cum = np.cumsum(p)
    cum[-1] = 1.0  # the geometric series sums to 1 up to rounding
    return np.searchsorted(cum, rng.random(n), side="right").astype(np.int64)


def range_proportional_probabilities(fitness: np.ndarray) -> np.ndarray:
    """P(row) proportional to (F - Fmin) / (Fmax - Fmin) (Zhang et al., eq. 11).

    The worst row gets probability 0; with Fmax == Fmin every row is equally likely.
    """
    f = np.asarray(fitness, dtype=np.float64)
    lo, hi = f.min(), f.max()
    if hi <= lo:
        return np.full(f.size, 1.0 / f.size)
    w = (f - lo) / (hi - lo)
    return w / w.sum()

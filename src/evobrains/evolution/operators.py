"""GAOT's real-valued operators (Houck, Joines & Kay 1995), as pure functions.

Each takes parent rows, the bounds and an explicit ``numpy.random.Generator``, returns new
rows, and never leaves the bounds. Semantics follow GAOT's MATLAB source (``ga.m`` and its operator
files); two deliberate differences are in ``docs/fidelity.md``: genes and
rows are chosen uniformly (GAOT's ``round(rand*(n-1))+1`` gives the two end indices half the
weight of the others), and mutations accept a mask of functional genes (Capi & Doya, sec. 2.2).

Crossovers return two children; mutations return one. Inputs are never modified.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "arith_xover",
    "heuristic_xover",
    "simple_xover",
    "unif_mutation",
    "boundary_mutation",
    "nonunif_mutation",
    "multi_nonunif_mutation",
    "nonunif_delta",
    "pick_gene",
]


def _rows(x: np.ndarray, y: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    x = np.asarray(x, dtype=np.float64)
    return x, (None if y is None else np.asarray(y, dtype=np.float64))


# -- crossovers ------------------------------------------------------------------------------


def arith_xover(
    x: np.ndarray, y: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """One scalar r ~ U(0,1): X' = rX + (1-r)Y, Y' = (1-r)X + rY (convex, so in bounds)."""
    x, y = _rows(x, y)
    r = rng.random()
    return r * x + (1.0 - r) * y, (1.0 - r) * x + r * y


def heuristic_xover(
    x: np.ndarray,
    y: np.ndarray,
    fx: float,
    fy: float,
    low: np.ndarray,
    high: np.ndarray,
    rng: np.random.Generator,
    *,
    retries: int = 3,
) -> tuple[np.ndarray, np.ndarray]:
    """Extrapolate from the worse parent through the better: X' = B + r(B - W).

    B is the fitter parent (on a tie the *second* parent counts as fitter, as GAOT's
    ``if P1 > P2`` does). Up to ``retries`` draws of r; the first X' inside all bounds is the
    first child, otherwise the first child is W. The second child is B unchanged.
    """
    x, y = _rows(x, y)
    better, worse = (x, y) if fx > fy else (y, x)
    for _ in range(retries):
        r = rng.random()
        child = better + r * (better - worse)
        if np.all(child >= low) and np.all(child <= high):
            return child, better.copy()
    return worse.copy(), better.copy()


def simple_xover(
    x: np.ndarray, y: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """One-point crossover: cut c ~ U{1..n-1}; the children swap their tails after c.

    A one-gene genome has no cut point: the children are copies of the parents.
    """
    x, y = _rows(x, y)
    n = x.shape[-1]
    if n < 2:
        return x.copy(), y.copy()
    c = int(rng.integers(1, n))  # 1..n-1
    return np.concatenate([x[:c], y[c:]]), np.concatenate([y[:c], x[c:]])


# -- mutations -------------------------------------------------------------------------------


def pick_gene(n: int, rng: np.random.Generator, mask: np.ndarray | None = None) -> int:
    """A gene index uniform over all genes, or over the True genes of ``mask``."""
    if mask is None:
        return int(rng.integers(0, n))
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        raise ValueError("mask has no functional gene to mutate")
    return int(idx[rng.integers(0, idx.size)])


def unif_mutation(
    x: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    rng: np.random.Generator,
    *,
    mask: np.ndarray | None = None,
) -> np.ndarray:
    """One random gene redrawn uniformly in its bounds."""
    x = np.array(x, dtype=np.float64)
    j = pick_gene(x.size, rng, mask)
    x[j] = low[j] + rng.random() * (high[j] - low[j])
    return x


def boundary_mutation(
    x: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    rng: np.random.Generator,
    *,
    mask: np.ndarray | None = None,
) -> np.ndarray:
    """One random gene set to its lower or its upper bound, 1/2 each."""
    x = np.array(x, dtype=np.float64)
    j = pick_gene(x.size, rng, mask)
    x[j] = low[j] if rng.random() < 0.5 else high[j]
    return x


def nonunif_delta(
    y: np.ndarray | float, u: np.ndarray | float, gen: int, max_gen: int, b: float
) -> np.ndarray | float:
    """GAOT's ``delta``: y * (u * (1 - G/Gmax))^b, with G/Gmax capped at 0.99 above 1.

    (GAOT's formula, not Michalewicz's y * (1 - u^((1 - G/Gmax)^b)).) For u in [0, 1] the
    result lies in [0, y], so ``x + delta(high - x)`` and ``x - delta(x - low)`` stay inside.
    """
    ratio = gen / max_gen
    if ratio > 1.0:
        ratio = 0.99
    return y * (u * (1.0 - ratio)) ** b


def nonunif_mutation(
    x: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    gen: int,
    max_gen: int,
    rng: np.random.Generator,
    *,
    b: float = 3.0,
    mask: np.ndarray | None = None,
) -> np.ndarray:
    """One random gene moved towards a bound by a step that shrinks with the generation.

    With probability 1/2 ``x + delta(high - x)``, else ``x - delta(x - low)``.
    """
    x = np.array(x, dtype=np.float64)
    j = pick_gene(x.size, rng, mask)
    up = rng.random() < 0.5
    u = rng.random()
    if up:
        x[j] = x[j] + nonunif_delta(high[j] - x[j], u, gen, max_gen, b)
    else:
        x[j] = x[j] - nonunif_delta(x[j] - low[j], u, gen, max_gen, b)
    return _clamp_rounding(x, low, high)


def multi_nonunif_mutation(
    x: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    gen: int,
    max_gen: int,
    rng: np.random.Generator,
    *,
    b: float = 3.0,
    mask: np.ndarray | None = None,
) -> np.ndarray:
    """Non-uniform mutation of every gene (every functional gene, with ``mask``), each with
    its own direction and u."""
    x = np.array(x, dtype=np.float64)
    n = x.size
    up = rng.random(n) < 0.5
    u = rng.random(n)
    moved = np.where(
        up,
        x + nonunif_delta(high - x, u, gen, max_gen, b),
        x - nonunif_delta(x - low, u, gen, max_gen, b),
    )
    if mask is not None:
        moved = np.where(mask, moved, x)
    return _clamp_rounding(moved, low, high)


def _clamp_rounding(x: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    # x + (high - x) * s with s <= 1 can overshoot high by one ulp in floating point;
    # this clamp only ever removes such rounding, never a real excursion.
    return np.minimum(np.maximum(x, low), high)

"""The start of GAOT's reproduction cycle, compiled: normalized geometric selection, the
arithmetic crossovers and the heuristic crossover calls, up to the first call whose parent is
a child nobody has evaluated yet.

:class:`~evobrains.evolution.gaot.GaotGA` runs this head and :func:`.gaot_tail.cycle_tail`
when ``compiled``; otherwise its Python path (:mod:`.selection`, :mod:`.operators`), which is
the reference: the same draws from the same generator in the same order, the same arithmetic
operation for operation, so the same population, fitness, staleness and requests bit for bit
(tests/test_gaot_tail.py). A generation of the paper's GA asks for about twenty rows, so the
few dozen small numpy calls of the Python head cost about as much as their episodes.

Selection reads a table of the rank weights, ``q' (1-q)^k`` for k = 0..N-1, that numpy
computed once (:func:`rank_weights`): a row's probability is its rank's entry, the same double
as :func:`.selection.norm_geom_probabilities` gives it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .gaot_tail import _put_children, cycle_tail

__all__ = ["rank_weights", "begin_cycle", "heuristic_calls", "rest_of_cycle", "whole_cycle"]


def rank_weights(q: float, n: int) -> np.ndarray:
    """(n,) normGeomSelect's probability of rank k + 1, computed as
    :func:`.selection.norm_geom_probabilities` computes it."""
    qprime = q / (1.0 - (1.0 - q) ** n)
    return qprime * (1.0 - q) ** np.arange(n, dtype=np.int64)


@njit(cache=True)
def _select(fitness: np.ndarray, weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """selection.norm_geom_select: N rows with replacement; ties rank the earlier row worse."""
    n = fitness.shape[0]
    order = np.argsort(fitness, kind="mergesort")  # stable, so the one order numpy gives
    p = np.empty(n)
    for k in range(n):
        p[order[k]] = weights[n - 1 - k]  # ascending position k has rank n - k
    cum = np.cumsum(p)
    cum[-1] = 1.0
    return np.searchsorted(cum, rng.random(n), side="right")


@njit(cache=True)
def begin_cycle(pop: np.ndarray, fitness: np.ndarray, weights: np.ndarray,
                rng: np.random.Generator, arith: int, keyed: bool) -> tuple:  # fmt: skip
    """The mating population (its rows, fitness, staleness, seed keys) after selection and
    ``arith`` arithmetic crossovers; ``keyed``: the changed rows are seeded as phase 0 (a
    heuristic crossover follows, which GAOT runs on evaluated rows)."""
    sel = _select(fitness, weights, rng)
    N = pop.shape[0]
    mating = np.empty_like(pop)
    fit = np.empty(N)
    for i in range(N):
        mating[i] = pop[sel[i]]
        fit[i] = fitness[sel[i]]
    stale = np.zeros(N, dtype=np.bool_)
    key = np.empty((N, 2), dtype=np.int64)
    for i in range(N):
        key[i, 0], key[i, 1] = -1, i
    for _ in range(arith):  # operators.arith_xover
        ac = rng.integers(0, N, size=2)
        a, c = ac[0], ac[1]
        r = rng.random()
        x, y = mating[a], mating[c]  # both children are new arrays before either is put
        ca, cc = r * x + (1.0 - r) * y, (1.0 - r) * x + r * y
        _put_children(mating, fit, stale, key, a, c, ca, cc)
    if keyed:
        for i in range(N):
            if stale[i]:
                key[i, 0] = 0
    return mating, fit, stale, key


@njit(cache=True)
def heuristic_calls(pop: np.ndarray, fit: np.ndarray, stale: np.ndarray, key: np.ndarray,
                    low: np.ndarray, high: np.ndarray, rng: np.random.Generator,
                    calls: int, retries: int, progress: np.ndarray) -> tuple:  # fmt: skip
    """Heuristic crossover calls until ``calls`` are done, or until a call's parent is stale.

    ``progress`` [calls done, parent a, parent c] (a = -1: no pair drawn yet) is updated in
    place. Returns (0, False) when every call is done, else (the batch phase that must be
    evaluated before the call, whether a parent is a child not yet keyed to a batch)."""
    N, n = pop.shape
    while progress[0] < calls:
        if progress[1] < 0:
            ac = rng.integers(0, N, size=2)
            a, c = ac[0], ac[1]
            if stale[a] or stale[c]:
                progress[1], progress[2] = a, c
                fresh = (stale[a] and key[a, 0] < 0) or (stale[c] and key[c, 0] < 0)
                return 2 + progress[0], fresh
        else:
            a, c = progress[1], progress[2]
            progress[1], progress[2] = -1, -1
        progress[0] += 1
        # operators.heuristic_xover: from the worse parent through the better (a tie: c)
        b, w = (a, c) if fit[a] > fit[c] else (c, a)
        better, worse = pop[b].copy(), pop[w].copy()
        first = worse
        for _ in range(retries):
            r = rng.random()
            child = better + r * (better - worse)
            inside = True
            for j in range(n):
                if not (child[j] >= low[j] and child[j] <= high[j]):
                    inside = False
                    break
            if inside:
                first = child
                break
        _put_children(pop, fit, stale, key, a, c, first, better)
    return 0, False


# Each call of a compiled function with a np.random.Generator costs about 10 us to unbox it
# (three ctypes casts), as much as the draws of a whole cycle: a generation of the paper's GA
# makes one call where its heuristic crossovers read no stale row (most generations), not
# three. Both are these functions in sequence, so the same bits (tests/test_gaot_tail.py).


@njit(cache=True)
def rest_of_cycle(pop: np.ndarray, fit: np.ndarray, stale: np.ndarray, key: np.ndarray,
                  low: np.ndarray, high: np.ndarray, rng: np.random.Generator,
                  calls: int, retries: int, progress: np.ndarray, tail_calls: np.ndarray,
                  shapes: np.ndarray, gen: int, max_gen: int, table: np.ndarray,
                  genes: np.ndarray, lo: np.ndarray, hi: np.ndarray, flag_start: int,
                  n_flags: int) -> tuple:  # fmt: skip
    """:func:`heuristic_calls`, then, once every call is done, :func:`.gaot_tail.cycle_tail`;
    returns what :func:`heuristic_calls` returns."""
    phase, fresh = heuristic_calls(pop, fit, stale, key, low, high, rng, calls, retries,
                                   progress)  # fmt: skip
    if phase == 0:
        cycle_tail(pop, fit, stale, key, low, high, rng, tail_calls, shapes, gen, max_gen,
                   table, genes, lo, hi, flag_start, n_flags)  # fmt: skip
    return phase, fresh


@njit(cache=True)
def whole_cycle(pop: np.ndarray, fitness: np.ndarray, weights: np.ndarray,
                rng: np.random.Generator, arith: int, keyed: bool, low: np.ndarray,
                high: np.ndarray, calls: int, retries: int, progress: np.ndarray,
                tail_calls: np.ndarray, shapes: np.ndarray, gen: int, max_gen: int,
                table: np.ndarray, genes: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                flag_start: int, n_flags: int) -> tuple:  # fmt: skip
    """:func:`begin_cycle` then :func:`rest_of_cycle`: (mating rows, fitness, staleness,
    seed keys, phase, fresh)."""
    mating, fit, stale, key = begin_cycle(pop, fitness, weights, rng, arith, keyed)
    phase, fresh = rest_of_cycle(mating, fit, stale, key, low, high, rng, calls, retries,
                                 progress, tail_calls, shapes, gen, max_gen, table, genes,
                                 lo, hi, flag_start, n_flags)  # fmt: skip
    return mating, fit, stale, key, phase, fresh

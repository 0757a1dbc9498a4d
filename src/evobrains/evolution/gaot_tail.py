"""The end of GAOT's reproduction cycle, compiled: the simple crossovers and the four
mutations, which nothing in the cycle interrupts (no operator after the heuristic
crossover reads fitness).

:class:`~evobrains.evolution.gaot.GaotGA` runs its cycle in Python up to here, and this
tail either through :func:`cycle_tail` or through the readable Python operators of
:mod:`.operators`, which are its reference: the same draws from the same generator in the
same order, the same arithmetic operation for operation, so the same population bit for bit
(tests/test_gaot_tail.py). Numba's ``np.random.Generator`` shares the bit generator's state
with the Python object and draws ``random`` and ``integers`` exactly as numpy does.

Functional-gene masks come from a table of every mask the layout has
(:meth:`~evobrains.genome.GenomeLayout.mask_table`), indexed by the row's structure.

One difference from numpy remains possible: numpy's power on arrays (multi-non-uniform
mutation's step) may use SVML on AVX-512 machines, whose last bit can differ from libm's
``pow``, which this kernel calls for every gene (as numpy does for one gene on any machine).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["cycle_tail", "TailMasks", "NO_MASKS"]

# (table (K, G) bool, count genes, lo, hi (C,) int64, flag start, flag count); K = 0: no masks
TailMasks = tuple
NO_MASKS: TailMasks = (np.ones((0, 0), dtype=np.bool_), np.zeros(0, np.int64),
                       np.zeros(0, np.int64), np.zeros(0, np.int64), 0, 0)  # fmt: skip


@njit(cache=True)
def _mask_row(x: np.ndarray, table: np.ndarray, genes: np.ndarray, lo: np.ndarray,
              hi: np.ndarray, flag_start: int, n_flags: int) -> int:  # fmt: skip
    """The table row of ``x``'s structure (:meth:`GenomeLayout.mask_table`'s radix)."""
    at = 0
    for c in range(genes.shape[0]):
        v = min(max(np.ceil(x[genes[c]]), lo[c]), hi[c])
        at = at * (hi[c] - lo[c] + 1) + int(v) - lo[c]
    for b in range(n_flags):
        at = at * 2 + (1 if x[flag_start + b] >= 0.5 else 0)
    return at


@njit(cache=True)
def _pick_gene(n: int, rng: np.random.Generator, table: np.ndarray, row: int) -> int:
    """operators.pick_gene: uniform over all genes, or over the row's functional ones."""
    if row < 0:
        return rng.integers(0, n)
    count = 0
    for j in range(n):
        count += table[row, j]
    if count == 0:
        raise ValueError("mask has no functional gene to mutate")
    k = rng.integers(0, count)
    for j in range(n):
        if table[row, j]:
            if k == 0:
                return j
            k -= 1
    return -1


@njit(cache=True)
def _delta(y: float, u: float, ratio: float, b: float) -> float:
    """operators.nonunif_delta with the ratio already capped."""
    return y * (u * (1.0 - ratio)) ** b


@njit(cache=True)
def _clamp(x: np.ndarray, low: np.ndarray, high: np.ndarray) -> None:
    for j in range(x.shape[0]):
        x[j] = min(max(x[j], low[j]), high[j])


@njit(cache=True)
def _put_children(pop: np.ndarray, fit: np.ndarray, stale: np.ndarray, key: np.ndarray,
                  a: int, c: int, ca: np.ndarray, cc: np.ndarray) -> None:  # fmt: skip
    """GaotGA._put_children: a child equal to a parent keeps its fitness (or its seeds)."""
    rows = (a, c)
    genes = (pop[a].copy(), pop[c].copy())
    f = (fit[a], fit[c])
    st = (stale[a], stale[c])
    k = (key[a].copy(), key[c].copy())
    for i in range(2):
        row = rows[i]
        child = ca if i == 0 else cc
        pop[row] = child
        matched = False
        for p in range(2):
            if np.array_equal(child, genes[p]):
                fit[row], stale[row] = f[p], st[p]
                if k[p][0] >= 0:
                    key[row, 0], key[row, 1] = k[p][0], k[p][1]
                else:
                    key[row, 0], key[row, 1] = -1, row
                matched = True
                break
        if not matched:
            stale[row] = True
            key[row, 0], key[row, 1] = -1, row


@njit(cache=True)
def cycle_tail(pop: np.ndarray, fit: np.ndarray, stale: np.ndarray, key: np.ndarray,
               low: np.ndarray, high: np.ndarray, rng: np.random.Generator,
               calls: np.ndarray, shapes: np.ndarray, gen: int, max_gen: int,
               table: np.ndarray, genes: np.ndarray, lo: np.ndarray, hi: np.ndarray,
               flag_start: int, n_flags: int) -> None:  # fmt: skip
    """In place on the cycle's population: ``calls`` [simple crossovers, boundary,
    multi-non-uniform, non-uniform, uniform mutations], ``shapes`` [b of multi-non-uniform,
    b of non-uniform]; a table with no rows: no functional-gene masks."""
    N, n = pop.shape
    for _ in range(calls[0]):  # simple crossover (operators.simple_xover)
        ac = rng.integers(0, N, size=2)
        a, c = ac[0], ac[1]
        ca, cc = pop[a].copy(), pop[c].copy()
        if n >= 2:
            cut = rng.integers(1, n)
            ca[cut:] = pop[c, cut:]
            cc[cut:] = pop[a, cut:]
        _put_children(pop, fit, stale, key, a, c, ca, cc)
    ratio = gen / max_gen
    if ratio > 1.0:
        ratio = 0.99
    for op in range(4):  # boundary, multi-non-uniform, non-uniform, uniform
        for _ in range(calls[1 + op]):
            a = rng.integers(0, N)
            x = pop[a]
            row = -1
            if table.shape[0] > 0:
                row = _mask_row(x, table, genes, lo, hi, flag_start, n_flags)
            child = x.copy()
            if op == 0:
                j = _pick_gene(n, rng, table, row)
                child[j] = low[j] if rng.random() < 0.5 else high[j]
            elif op == 1:
                up = rng.random(n) < 0.5
                u = rng.random(n)
                b = shapes[0]
                for j in range(n):
                    if row < 0 or table[row, j]:
                        if up[j]:
                            child[j] = x[j] + _delta(high[j] - x[j], u[j], ratio, b)
                        else:
                            child[j] = x[j] - _delta(x[j] - low[j], u[j], ratio, b)
                _clamp(child, low, high)
            elif op == 2:
                j = _pick_gene(n, rng, table, row)
                up1 = rng.random() < 0.5
                u1 = rng.random()
                if up1:
                    child[j] = x[j] + _delta(high[j] - x[j], u1, ratio, shapes[1])
                else:
                    child[j] = x[j] - _delta(x[j] - low[j], u1, ratio, shapes[1])
                _clamp(child, low, high)
            else:
                j = _pick_gene(n, rng, table, row)
                child[j] = low[j] + rng.random() * (high[j] - low[j])
            if not np.array_equal(child, x):
                pop[a] = child
                stale[a] = True
                key[a, 0], key[a, 1] = -1, a

"""Example creation: a GA whose chromosomes are the inputs already in the training set.

Zhang et al., sec. 2: "A genetic algorithm was used to create new input vectors from existing
ones by considering them as chromosomes." An input here is a point of a discrete grid, written
as integer coordinates ``(D,)`` (for the arm: the cell ``(ix, iy, iz)`` whose one-hot code is
the 30-bit input). Operators respect the code's structure: crossover cuts only at coordinate
boundaries, so a child is always a valid one-hot input, and mutation moves one coordinate by one
cell by default (:func:`step_mutation`, or up to k cells), so a child stays near its parent
unless crossover joined distant parents; :func:`redraw_mutation` instead redraws the coordinate
anywhere on its axis (the usual mutation of a one-hot gene: the hot bit moves anywhere).

Everything is a pure function of its arguments and an explicit ``numpy.random.Generator``; none
needs a model, so the generator serves any learner (see :mod:`evobrains.active.select`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

__all__ = [
    "Points",
    "ravel",
    "one_point_crossover",
    "uniform_crossover",
    "step_mutation",
    "redraw_mutation",
    "MUTATIONS",
    "generate_candidates",
    "evolve_candidates",
    "CROSSOVERS",
]

Points = np.ndarray  # (N, D) int64 grid coordinates


def ravel(points: Points, shape: Sequence[int]) -> np.ndarray:
    """(N,) int64 ids of grid points (row-major), for set operations."""
    points = np.asarray(points, dtype=np.int64).reshape(-1, len(shape))
    return np.ravel_multi_index(tuple(points.T), tuple(shape)).astype(np.int64)


def one_point_crossover(a: Points, b: Points, rng: np.random.Generator) -> Points:
    """Children ``a[:c] + b[c:]`` with a cut ``c`` in 1..D-1, drawn per row (a coordinate
    boundary of the chromosome)."""
    n, d = a.shape
    if d < 2:
        return a.copy()
    cut = rng.integers(1, d, size=n)
    take_b = np.arange(d)[None, :] >= cut[:, None]
    return np.where(take_b, b, a)


def uniform_crossover(a: Points, b: Points, rng: np.random.Generator) -> Points:
    """Each coordinate from ``a`` or ``b`` with probability 1/2."""
    return np.where(rng.random(a.shape) < 0.5, b, a)


CROSSOVERS = {"one_point": one_point_crossover, "uniform": uniform_crossover}


def step_mutation(
    points: Points,
    shape: Sequence[int],
    rng: np.random.Generator,
    *,
    rows: np.ndarray | None = None,
    max_step: int = 1,
) -> Points:
    """Move one random coordinate of each selected row by 1..``max_step`` cells, either way.

    The step's size is uniform in 1..``max_step`` (default 1: one cell) and its sign is +/-
    with probability 1/2. At the grid's edge the step is reflected inward (and clipped to the
    axis), so the point always moves. ``rows`` is a boolean mask (default: all rows).
    """
    out = np.array(points, dtype=np.int64, copy=True)
    n, d = out.shape
    if rows is None:
        rows = np.ones(n, dtype=bool)
    hi = np.asarray(shape, dtype=np.int64) - 1
    coord = rng.integers(0, d, size=n)
    step = np.where(rng.random(n) < 0.5, -1, 1)
    if max_step < 1:
        raise ValueError(f"max_step: got {max_step}; allowed: >= 1")
    if max_step > 1:  # drawn only then, so that one-cell steps keep their random stream
        step = step * rng.integers(1, max_step + 1, size=n)
    r = np.arange(n)
    moved = out[r, coord] + step
    moved = np.where(moved < 0, -moved, moved)  # reflect at the edges
    moved = np.where(moved > hi[coord], 2 * hi[coord] - moved, moved)
    moved = np.clip(moved, 0, hi[coord])
    # A step reflected back onto its start (x + s = 2 edge - x) goes to that edge instead.
    same = moved == out[r, coord]
    moved = np.where(same, np.clip(out[r, coord] + step, 0, hi[coord]), moved)
    # A grid axis of size 1 cannot move; keep the point there.
    moved = np.where(hi[coord] == 0, 0, moved)
    out[r[rows], coord[rows]] = moved[rows]
    return out


def redraw_mutation(
    points: Points,
    shape: Sequence[int],
    rng: np.random.Generator,
    *,
    rows: np.ndarray | None = None,
    max_step: int = 1,
) -> Points:
    """Redraw one random coordinate of each selected row uniformly among the *other* cells of
    its axis (a one-hot gene whose hot bit moves anywhere in its field). ``max_step`` is
    ignored (the signature matches :func:`step_mutation`); an axis of size 1 cannot move."""
    del max_step
    out = np.array(points, dtype=np.int64, copy=True)
    n, d = out.shape
    if rows is None:
        rows = np.ones(n, dtype=bool)
    size = np.asarray(shape, dtype=np.int64)
    coord = rng.integers(0, d, size=n)
    span = np.maximum(size[coord] - 1, 1)
    r = np.arange(n)
    # a draw in 1..size-1 added modulo size: uniform over the other cells of the axis
    moved = (out[r, coord] + 1 + np.floor(rng.random(n) * span).astype(np.int64)) % size[coord]
    moved = np.where(size[coord] == 1, 0, moved)
    out[r[rows], coord[rows]] = moved[rows]
    return out


MUTATIONS = {"step": step_mutation, "redraw": redraw_mutation}


def generate_candidates(
    parents: Points,
    *,
    shape: Sequence[int],
    n: int,
    rng: np.random.Generator,
    exclude: Points | None = None,
    crossover: str = "one_point",
    crossover_rate: float = 0.7,
    mutation_rate: float = 0.5,
    parent_weights: np.ndarray | None = None,
    max_walk: int = 64,
    mutation_step: int = 1,
    mutation: str = "step",
) -> Points:
    """One GA generation of up to ``n`` new, distinct grid points bred from ``parents``.

    Pairs of parents are drawn (uniformly, or in proportion to ``parent_weights``, e.g. their
    current errors); a pair is crossed with ``crossover_rate`` (else the child copies the first
    parent), and a child is mutated by :func:`step_mutation` (steps of 1..``mutation_step``
    cells; ``mutation="redraw"``: :func:`redraw_mutation`) with ``mutation_rate``. A child that
    is a parent, in ``exclude`` or a repeat of another child is rejected; rejected children are
    mutated again (a random walk from where they stand, at most ``max_walk`` steps), so
    that the search cannot stall in a region it has filled. Fewer than ``n`` come back only
    when the walk runs out, which in practice means the grid is nearly full.

    Returns ``(m, D)`` int64 points, ``m <= n``, in the order they were bred.

    Example: around any model with ``predict`` (here a stand-in for a scikit-learn estimator),
    breed queries from what is labelled, let the teacher label them and keep the critical one::

        >>> import numpy as np
        >>> from evobrains.active import generate_candidates, select_critical
        >>> class Mean:                      # e.g. sklearn.neighbors.KNeighborsRegressor()
        ...     def predict(self, X):
        ...         return np.full((len(X), 1), 0.5)
        >>> teacher = lambda P: (P.sum(axis=1, keepdims=True) / 18.0)  # the oracle
        >>> labelled = np.array([[0, 0], [1, 0]])
        >>> rng = np.random.default_rng(0)
        >>> cand = generate_candidates(labelled, shape=(10, 10), n=6, rng=rng)
        >>> cand.shape
        (6, 2)
        >>> X, Y = cand / 9.0, teacher(cand)  # the model's input code and the teacher's labels
        >>> pick = select_critical(Mean(), X, Y, k=2)  # rows of the two largest errors
        >>> new_X, new_Y = X[pick], Y[pick]  # ...to add to the estimator's training set
        >>> len(pick)
        2
    """
    parents = np.asarray(parents, dtype=np.int64)
    shape = tuple(int(s) for s in shape)
    d = len(shape)
    if parents.ndim != 2 or parents.shape[1] != d or parents.shape[0] == 0:
        raise ValueError(f"parents: got shape {parents.shape}; allowed: (P >= 1, {d})")
    if crossover not in CROSSOVERS:
        raise ValueError(f"crossover: got {crossover!r}; allowed: one of {', '.join(CROSSOVERS)}")
    if mutation not in MUTATIONS:
        raise ValueError(f"mutation: got {mutation!r}; allowed: one of {', '.join(MUTATIONS)}")
    mutate = MUTATIONS[mutation]
    if n <= 0:
        return np.empty((0, d), dtype=np.int64)
    taken = set(ravel(parents, shape).tolist())
    if exclude is not None and len(exclude):
        taken.update(ravel(exclude, shape).tolist())
    p = None
    if parent_weights is not None:
        w = np.asarray(parent_weights, dtype=np.float64).reshape(-1)
        if w.shape[0] != parents.shape[0] or not np.all(np.isfinite(w)) or np.any(w < 0):
            raise ValueError("parent_weights: got invalid values; allowed: (P,) finite and >= 0")
        p = w / w.sum() if w.sum() > 0 else None

    # Breed all n at once (batch first), then walk the rejected ones until they are new.
    i = rng.choice(parents.shape[0], size=n, p=p)
    j = rng.choice(parents.shape[0], size=n, p=p)
    children = CROSSOVERS[crossover](parents[i], parents[j], rng)
    children = np.where((rng.random(n) < crossover_rate)[:, None], children, parents[i])
    children = mutate(
        children, shape, rng, rows=rng.random(n) < mutation_rate, max_step=mutation_step
    )

    out: list[np.ndarray] = []
    pending = children
    for _ in range(max_walk + 1):
        ids = ravel(pending, shape)
        keep = np.zeros(len(ids), dtype=bool)
        for r, t in enumerate(ids.tolist()):
            if t not in taken:
                taken.add(t)
                keep[r] = True
        out.extend(pending[keep])
        pending = pending[~keep]
        if len(pending) == 0:
            break
        pending = mutate(pending, shape, rng, max_step=mutation_step)
    if not out:
        return np.empty((0, d), dtype=np.int64)
    return np.stack(out).astype(np.int64)


def evolve_candidates(
    parents: Points,
    fitness: Callable[[Points], np.ndarray],
    *,
    shape: Sequence[int],
    n: int,
    generations: int,
    rng: np.random.Generator,
    exclude: Points | None = None,
    parent_weights: np.ndarray | None = None,
    **ga: Any,
) -> tuple[Points, np.ndarray]:
    """Several GA generations over a population seeded from ``parents``; the ``n`` fittest.

    Generation 1 breeds ``n`` children from ``parents`` (:func:`generate_candidates`, with the
    operators' keyword arguments ``ga``; ``parent_weights`` weigh ``parents`` in this generation
    only); every later generation breeds ``n`` children from the current population. The
    population is the ``n`` fittest children found so far ((mu + lambda) truncation: a child
    joins only by beating a member). ``fitness(points) -> (m,)`` scores points (larger = more
    wanted); it is called once per generation, on that generation's children only, so a
    fitness that asks a teacher asks about each child once. Children are never parents, never
    in ``exclude`` and never a point scored before.

    Returns ``(points (m, D), fitness (m,))``, fittest first (ties: the earlier child first),
    ``m <= n``. With ``generations=1`` the points are those of one :func:`generate_candidates`
    call, sorted by fitness.

    Example: walk away from what is labelled with a model-free fitness, the distance to the
    nearest labelled point::

        >>> import numpy as np
        >>> from evobrains.active import evolve_candidates, novelty
        >>> labelled = np.array([[0, 0]])
        >>> far = lambda P: novelty(P, labelled)
        >>> rng = np.random.default_rng(0)
        >>> pts, fit = evolve_candidates(
        ...     labelled, far, shape=(10, 10), n=4, generations=8, rng=rng, mutation_rate=1.0
        ... )
        >>> bool(fit.min() > 1.0)  # eight generations travel beyond the one-cell neighbours
        True
    """
    if generations < 1:
        raise ValueError(f"generations: got {generations}; allowed: >= 1")
    shape = tuple(int(s) for s in shape)
    d = len(shape)
    parents = np.asarray(parents, dtype=np.int64)
    seen = [np.asarray(exclude, dtype=np.int64).reshape(-1, d)] if exclude is not None else []
    pop = np.empty((0, d), dtype=np.int64)
    pop_fit = np.empty(0)
    breeders, weights = parents, parent_weights
    for _ in range(generations):
        kids = generate_candidates(
            breeders,
            shape=shape,
            n=n,
            rng=rng,
            exclude=np.vstack([parents, pop, *seen]),
            parent_weights=weights,
            **ga,
        )
        if len(kids) == 0:
            break
        seen.append(kids)
        f = np.asarray(fitness(kids), dtype=np.float64).reshape(-1)
        if f.shape[0] != kids.shape[0]:
            raise ValueError(f"fitness: got {f.shape[0]} values; allowed: one per point")
        allp = np.vstack([pop, kids])
        allf = np.concatenate([pop_fit, f])
        keep = np.argsort(-allf, kind="stable")[:n]
        pop, pop_fit = allp[keep], allf[keep]
        breeders, weights = pop, None
    return pop, pop_fit

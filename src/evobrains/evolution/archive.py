"""A grid archive of elites over behaviour descriptors in [0, 1]^D (MAP-Elites' map).

Plain arrays, so it checkpoints as they are: ``genomes`` (cells, G), ``fitness`` (cells,),
``descriptors`` (cells, D), ``counts`` (cells,): how many scores the cell's fitness averages
(0: empty). Shared by :mod:`.map_elites` and :mod:`.cma_me`.

Noisy fitness fills a grid with lucky elites: a child scored on a few lucky episodes beats the
well-measured elite of its cell, and the fittest cells are the luckiest. ``reevaluate`` folds
fresh scores into elites' means after the fact; ``confirm`` stops luck at the door: a child
that would enter is scored ``confirm`` more times in the next generation, and enters only if
the mean of all its scores (and descriptors) still earns the cell (adaptive sampling,
Justesen, Risi & Mouret 2019, "MAP-Elites for noisy domains by adaptive sampling").

A deceptive task's searches settle in different basins, and one that has settled rarely
leaves (Capi & Doya's foraging: controllers that follow the layout's geometry instead of the
sequence). ``restarts`` runs that many independent searches one after another in a run, each
from a fresh archive of ``initial`` random genomes, the generations shared evenly; finished
archives are kept (``pool_*`` arrays), and the run's candidates are the fittest of every
search, so the held-out selection chooses among them.

When a run's episodes change (incremental evolution, ``[training] from_generation``), the
archive's scores are of the old world: :meth:`ArchiveSearch.world_changed` makes the next
request a re-score of every elite there, and its tell rebuilds the map from those scores
(``world_change``: rebuild, rescore in place, or keep; ``keep_old_archive`` pools the old one).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..params import Boolean, ConfigError, Interval, Options, Params, param
from .base import (
    EvalRequest,
    GenerationStats,
    QualityDiversity,
    checkpoint_meta,
    generator_from,
    restore_counters,
)

__all__ = [
    "ArchiveParams",
    "ArchiveSearch",
    "GridParams",
    "GridArchive",
    "check_restarts",
    "ARRAYS",
    "NEW",
    "IMPROVED",
    "NOT_ADDED",
]


@dataclass(frozen=True)
class GridParams(Params):
    """A grid archive's fields, shared by every quality-diversity table (``[map_elites]``,
    ``[cma_me]``, ``[ribs_cma_me]``)."""

    bins: int = param(20, Interval(int, 2, 1000), "cells per descriptor axis")
    descriptors: int = param(2, Interval(int, 1, 3), "behaviour descriptors (axes) in [0, 1]")
    initial: int = param(1000, Interval(int, 1, 10_000_000), "random genomes in generation 0")


@dataclass(frozen=True)
class ArchiveParams(GridParams):
    """The project's archive search's fields, shared by the ``[map_elites]`` and ``[cma_me]``
    tables."""

    reevaluate: float = param(
        0.1, Interval(float, 0, 1, closed="left"), "share of each generation re-scoring elites"
    )
    confirm: int = param(
        0,
        Interval(int, 0, 100),
        "extra scores a child must get before it enters the archive (0: enters at once); the "
        "children that would gain most are confirmed, at most half of a generation's rows",
    )
    restarts: int = param(
        1,
        Interval(int, 1, 1000),
        "independent searches one after another, each from a fresh archive of 'initial' "
        "random genomes, the generations shared evenly; candidates come from every search",
    )
    keep_old_archive: bool = param(
        False,
        Boolean(),
        "when the episodes change, keep the archive as it was among the run's candidates "
        "(as restarts keep finished searches), for the held-out selection to choose from",
    )
    world_change: str = param(
        "rebuild",
        Options(("rebuild", "rescore", "keep")),
        "when the search's episodes change (training.from_generation): 'rebuild' re-scores "
        "every elite in the new world and rebuilds the map from those scores and "
        "descriptors; 'rescore' re-scores them and keeps each in its cell (fitness the new "
        "score, count 1); 'keep' keeps the archive, whose old scores re-evaluation wears away",
    )


def check_restarts(algorithm: str, restarts: int, generations: int) -> None:
    """Every search of a run with restarts gets a generation (one ConfigError otherwise)."""
    if restarts > max(generations, 1):
        raise ConfigError(
            f"{algorithm}.restarts: got {restarts}; allowed: at most the run's generations "
            f"({generations}), so that every search has one"
        )


ARRAYS = ("genomes", "fitness", "descriptors", "counts")
NOT_ADDED, IMPROVED, NEW = 0, 1, 2  # insertion status, as CMA-ME ranks them
REMAP_PHASE = 1  # the elites' re-scores after a change of world: seeds apart from phase 0's


class GridArchive:
    def __init__(self, bins: int, dims: int, genes: int) -> None:
        self.bins, self.dims = bins, dims
        cells = bins**dims
        self.genomes = np.zeros((cells, genes))
        self.fitness = np.full(cells, -np.inf)
        self.descriptors = np.zeros((cells, dims))
        self.counts = np.zeros(cells, np.int64)

    def cell_of(self, descriptors: np.ndarray) -> np.ndarray:
        """(N,) cell index of descriptors (N, D) in [0, 1] (clipped; NaN counts as 0)."""
        b = self.bins
        d = np.nan_to_num(np.asarray(descriptors, dtype=np.float64), nan=0.0)
        idx = np.clip((d * b).astype(np.int64), 0, b - 1)
        return np.ravel_multi_index(idx.T, (b,) * self.dims)

    @property
    def filled(self) -> np.ndarray:
        return np.flatnonzero(self.counts > 0)

    def judge(self, fitness: np.ndarray, desc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What inserting rows would do, without inserting: the status (N,) (``NEW``,
        ``IMPROVED``, ``NOT_ADDED``) and the gain (N,): the fitness over the cell's (the
        fitness itself for a new cell)."""
        cells = self.cell_of(desc)
        before = self.fitness[cells]
        empty = self.counts[cells] == 0
        gain = np.where(empty, fitness, fitness - before)
        status = np.where(empty, NEW, np.where(fitness > before, IMPROVED, NOT_ADDED))
        return status, gain

    def insert(self, genomes: np.ndarray, fitness: np.ndarray, desc: np.ndarray,
               counts: int = 1) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """Add each row whose cell is empty or less fit, its fitness the mean of ``counts``
        scores. Returns :meth:`judge`'s status and gain. Rows sharing a cell are judged
        against the archive before the batch, and the fittest of them is kept, so the
        batch's order does not matter."""
        status, gain = self.judge(fitness, desc)
        cells = self.cell_of(desc)
        order = np.lexsort((-fitness, cells))
        first = np.r_[True, cells[order][1:] != cells[order][:-1]]
        for k in order[first]:
            if status[k] != NOT_ADDED:
                c = cells[k]
                self.genomes[c], self.fitness[c] = genomes[k], fitness[k]
                self.descriptors[c], self.counts[c] = desc[k], counts
        return status, gain

    def rescore(self, cells: np.ndarray, fitness: np.ndarray) -> None:
        """Fold new scores of elites into their means; they stay in their cells."""
        k = self.counts[cells]
        self.fitness[cells] = (self.fitness[cells] * k + fitness) / (k + 1)
        self.counts[cells] = k + 1

    def elites(self) -> dict[str, np.ndarray]:
        """The filled cells: ``cell`` and the archive's arrays at them."""
        c = self.filled
        return {"cell": c, **{k: getattr(self, k)[c].copy() for k in ARRAYS}}

    def best(self) -> tuple[np.ndarray, float]:
        f = self.filled
        c = f[int(np.argmax(self.fitness[f]))]
        return self.genomes[c].copy(), float(self.fitness[c])

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k).copy() for k in ARRAYS}

    def load(self, arrays: dict[str, np.ndarray]) -> None:
        if arrays["genomes"].shape != self.genomes.shape:
            raise ValueError(
                f"checkpoint archive has shape {arrays['genomes'].shape}, "
                f"config expects {self.genomes.shape}"
            )
        for k in ARRAYS:
            setattr(self, k, np.array(arrays[k], dtype=getattr(self, k).dtype))


def told_values(req: EvalRequest | None, fitness: np.ndarray, descriptors: np.ndarray | None,
                dims: int) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """A quality-diversity tell's fitness (N,) and descriptors (N, ``dims``) as float64,
    checked against the pending request ``req``."""
    if req is None:
        raise RuntimeError("tell() without a pending ask()")
    n = req.genomes.shape[0]
    f = np.asarray(fitness, dtype=np.float64).reshape(-1)
    if descriptors is None:
        raise ValueError("descriptors: got None; allowed: (N, D) behaviour descriptors")
    d = np.asarray(descriptors, dtype=np.float64).reshape(n, -1)
    if f.shape[0] != n or d.shape[1] != dims:
        raise ValueError(
            f"fitness/descriptors: got {f.shape[0]} values and {d.shape} descriptors; "
            f"allowed: {n} values and ({n}, {dims})"
        )
    if not np.all(np.isfinite(f)):
        raise ValueError("fitness: values must be finite")
    return f, d


class ArchiveSearch(QualityDiversity):
    """What MAP-Elites and CMA-ME share: the archive, the re-scored elites, ask/tell
    bookkeeping and checkpoints. A subclass makes the children (:meth:`_children`), may
    learn from how they fared (:meth:`_learn`), and names its extra state arrays
    (``state_arrays``)."""

    name = "archive"
    first_generation = 0
    state_arrays: tuple[str, ...] = ()
    # children waiting for their confirming scores (fixed capacity, so they checkpoint as
    # arrays of one shape): genome, first score, first descriptors; ``queue_size`` are in use
    queue_arrays = ("queue_genomes", "queue_fitness", "queue_descriptors", "queue_size")
    # the archives of finished searches (``restarts`` > 1), slot k holding search k
    pool_arrays = tuple(f"pool_{k}" for k in ARRAYS) + ("searches_done",)

    @staticmethod
    def total_dependence(params: ArchiveParams) -> str:
        """Why a run cannot be continued past its ``generations`` ('' when it can): nothing
        reads the total but the restarts' schedule."""
        if params.restarts > 1:
            return "shares its generations evenly among its restarts"
        return ""

    def __init__(self, layout: object, params: object, *, population: int, generations: int,
                 rng: np.random.Generator) -> None:  # fmt: skip
        self.layout, self.params = layout, params
        self.population, self.generations, self.rng = population, generations, rng
        self.archive = GridArchive(params.bins, params.descriptors, layout.size)
        self.generation = 0
        self.evaluations = 0
        self.started = False
        self._pending: object = None
        self._reeval = np.zeros(0, np.int64)
        cap = self.confirm_capacity
        self.queue_genomes = np.zeros((cap, layout.size))
        self.queue_fitness = np.zeros(cap)
        self.queue_descriptors = np.zeros((cap, params.descriptors))
        self.queue_size = np.zeros((), np.int64)
        R = params.restarts
        check_restarts(self.name, R, generations)
        if params.keep_old_archive and R > 1:
            raise ConfigError(f"{self.name}.keep_old_archive: got true; allowed: false with "
                              f"restarts > 1 (got {R})")  # fmt: skip
        a = self.archive
        slots = R - 1 + int(params.keep_old_archive)  # finished searches, the old archive
        self.pool_genomes = np.zeros((slots, *a.genomes.shape))
        self.pool_fitness = np.full((slots, *a.fitness.shape), -np.inf)
        self.pool_descriptors = np.zeros((slots, *a.descriptors.shape))
        self.pool_counts = np.zeros((slots, *a.counts.shape), np.int64)
        self.searches_done = np.zeros((), np.int64)
        self._fresh = False  # the pending request is a new search's random start
        self._remap = False  # the pending request re-scores the elites in a new world

    @property
    def confirm_capacity(self) -> int:
        """Children confirmed per generation at most: their rows fill half of what the
        re-scores leave."""
        c = self.params.confirm
        rest = self.population - int(round(self.params.reevaluate * self.population))
        return rest // (2 * c) if c else 0

    # -- subclass hooks ---------------------------------------------------------------------
    def _children(self, n: int) -> np.ndarray:
        raise NotImplementedError

    def _learn(self, children: np.ndarray, status: np.ndarray, gain: np.ndarray) -> None:
        return None

    def _new_search(self) -> None:
        """A restart: forget what was learnt from the previous search's archive."""
        return None

    # -- restarts ---------------------------------------------------------------------------
    def _next_search_due(self) -> bool:
        """Search k + 1 starts after generation (k + 1) * generations // restarts."""
        k = int(self.searches_done)
        if k + 1 >= self.params.restarts:
            return False
        return self.generation >= (k + 1) * self.generations // self.params.restarts

    def _pool_archive(self) -> None:
        """The present archive into the next pool slot (a finished search, or the archive
        from before a change of world)."""
        k = int(self.searches_done)
        for name in ARRAYS:
            getattr(self, f"pool_{name}")[k] = getattr(self.archive, name)
        self.searches_done = np.array(k + 1, np.int64)

    def _start_next_search(self) -> EvalRequest:
        self._pool_archive()
        self.archive = GridArchive(self.params.bins, self.params.descriptors, self.layout.size)
        self.queue_size = np.zeros((), np.int64)
        self._new_search()
        g = self.layout.random(self.rng, self.params.initial)
        self._fresh = True
        return EvalRequest(g, np.arange(g.shape[0]), self.generation + 1, 0)

    def _archives(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """(genomes, fitness) of every search's archive so far, empty cells at -inf."""
        done = int(self.searches_done)
        pool = [(self.pool_genomes[k], self.pool_fitness[k]) for k in range(done)]
        return [*pool, (self.archive.genomes, self.archive.fitness)]

    def world_changed(self) -> None:
        """The episodes change from the next generation on: the next :meth:`ask` re-scores
        every elite of the present archive (the generation's seeds, phase ``REMAP_PHASE``),
        and its :meth:`tell` rebuilds the archive from those scores and descriptors alone
        (each one score), returning None: no generation passes. Cells then hold what earns
        them in the new world, and elites that now share a cell keep the fittest. Children
        waiting for their confirming scores are dropped (their first score is of the old
        world); earlier searches' archives (``restarts``) keep their scores, and the
        held-out selection re-scores their candidates in the new world with the rest.
        That is ``world_change = "rebuild"``; with "rescore" each elite keeps its cell and
        its descriptors and takes its new score (count 1), so every lineage survives the
        change; with "keep" nothing happens to the archive: the lineages keep their cells
        and scores, and each re-evaluation folds a new-world score into an elite's mean.
        With ``keep_old_archive`` the archive as it was joins the pool first: its elites
        stay candidates for the held-out selection, with their old-world scores."""
        if self._pending is not None or not self.started:
            raise RuntimeError("world_changed() is only defined between generations, after one")
        if self.params.keep_old_archive and not int(self.searches_done):
            self._pool_archive()  # slot 0: keep_old_archive rules out restarts
        if self.params.world_change == "keep":
            return
        g = self.archive.genomes[self.archive.filled].copy()
        self.queue_size = np.zeros((), np.int64)
        self._remap = True
        self._pending = EvalRequest(g, np.arange(g.shape[0]), self.generation + 1, REMAP_PHASE)

    def _rebuild(self, genomes: np.ndarray, fitness: np.ndarray, desc: np.ndarray) -> None:
        if self.params.world_change == "rescore":  # the rows are the filled cells, in order
            cells = self.archive.filled
            self.archive.fitness[cells], self.archive.counts[cells] = fitness, 1
            return
        self.archive = GridArchive(self.params.bins, self.params.descriptors, self.layout.size)
        self.archive.insert(genomes, fitness, desc, counts=1)

    # -- ask / tell -------------------------------------------------------------------------
    def ask(self) -> EvalRequest:
        if (again := self._asked_again()) is not None:
            return again
        if not self.started:
            return self._random_start(self.params.initial)
        if self._next_search_due():
            self._pending = self._start_next_search()
            return self._pending
        filled = self.archive.filled
        n_re = min(int(round(self.params.reevaluate * self.population)), filled.size)
        queued = np.repeat(self.queue_genomes[: int(self.queue_size)], self.params.confirm, axis=0)
        children = self._children(self.population - n_re - queued.shape[0])
        self._reeval = np.sort(self.rng.choice(filled, size=n_re, replace=False))
        genomes = np.vstack([children, self.archive.genomes[self._reeval], queued])
        self._pending = EvalRequest(genomes, np.arange(genomes.shape[0]), self.generation + 1, 0)
        return self._pending

    def tell(
        self, fitness: np.ndarray, descriptors: np.ndarray | None = None
    ) -> GenerationStats | None:
        req = self._pending
        f, d = told_values(req, fitness, descriptors, self.params.descriptors)
        n = req.genomes.shape[0]
        self._pending = None
        self.evaluations += n
        if self._remap:
            self._remap = False
            self._rebuild(req.genomes, f, d)
            return None
        fresh, self._fresh = self._fresh, False
        n_re, n_q, c = self._reeval.size, int(self.queue_size), self.params.confirm
        n_kids = n - n_re - n_q * c
        if n_re:
            self.archive.rescore(self._reeval, f[n_kids : n_kids + n_re])
        if n_q:  # the first score and the confirming ones, each one evaluation
            fq = f[n_kids + n_re :].reshape(n_q, c).sum(axis=1) + self.queue_fitness[:n_q]
            dq = d[n_kids + n_re :].reshape(n_q, c, -1).sum(axis=1) + self.queue_descriptors[:n_q]
            self.archive.insert(self.queue_genomes[:n_q], fq / (c + 1), dq / (c + 1), c + 1)
            self.queue_size = np.zeros((), np.int64)
        kids, fk, dk = req.genomes[:n_kids], f[:n_kids], d[:n_kids]
        if self.started and c and not fresh:
            status, gain = self.archive.judge(fk, dk)
            cand = np.flatnonzero(status != NOT_ADDED)
            keep = cand[np.argsort(-gain[cand], kind="stable")[: self.confirm_capacity]]
            self.queue_size = np.array(keep.size, np.int64)
            self.queue_genomes[: keep.size] = kids[keep]
            self.queue_fitness[: keep.size] = fk[keep]
            self.queue_descriptors[: keep.size] = dk[keep]
        else:
            status, gain = self.archive.insert(kids, fk, dk)
        if self.started:
            if not fresh:
                self._learn(kids, status, gain)
            self.generation += 1
        self._reeval = np.zeros(0, np.int64)
        self.started = True
        return self.stats()

    def stats(self) -> GenerationStats:
        f = self.archive.fitness[self.archive.filled]
        return GenerationStats(self.generation, self.evaluations, float(f.max()),
                               float(f.mean()), float(f.std()))  # fmt: skip

    def best(self) -> tuple[np.ndarray, float]:
        """The fittest elite of every search so far (by its mean score)."""
        g, f = max(self._archives(), key=lambda a: float(a[1].max()))
        i = int(np.argmax(f))
        return g[i].copy(), float(f[i])

    def elites(self) -> dict[str, np.ndarray]:
        """The present search's archive (with restarts, the last search's)."""
        return self.archive.elites()

    def candidates(self, k: int) -> np.ndarray:
        """The ``k`` fittest elites (by their mean score) of each search, fittest first:
        what a run re-scores on held-out episodes to choose the genome it reports."""
        out = []
        for g, f in self._archives():
            filled = np.flatnonzero(np.isfinite(f))
            out.append(g[filled[np.argsort(-f[filled], kind="stable")[:k]]])
        return np.vstack(out).copy()

    # -- checkpoint -------------------------------------------------------------------------
    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Plain arrays and JSON-able scalars; only between generations."""
        if self._pending is not None:
            raise RuntimeError("state() is only defined between generations")
        arrays = self.archive.arrays()
        arrays.update({k: np.array(getattr(self, k)) for k in self._extra_arrays(self.params)})
        return arrays, checkpoint_meta(self)

    @classmethod
    def _extra_arrays(cls, params: ArchiveParams) -> tuple[str, ...]:
        """State beyond the archive; the optional parts only when in use, so checkpoints
        written without them load as before."""
        return (cls.state_arrays + (cls.queue_arrays if params.confirm else ())
                + (cls.pool_arrays if params.restarts > 1 or params.keep_old_archive
                   else ()))  # fmt: skip

    @classmethod
    def from_state(cls, layout: object, params: object, arrays: dict[str, np.ndarray],
                   meta: dict, *, population: int, generations: int) -> ArchiveSearch:  # fmt: skip
        rng = generator_from(cls, meta)
        algo = cls(layout, params, population=population, generations=generations, rng=rng)
        algo.archive.load(arrays)
        for k in cls._extra_arrays(params):
            if k not in arrays:
                raise ValueError(f"checkpoint has no {k}: it was not written with these settings")
            want = np.shape(getattr(algo, k))
            if np.shape(arrays[k]) != want:
                raise ValueError(f"checkpoint {k} has shape {np.shape(arrays[k])}, expected {want}")
            setattr(algo, k, np.array(arrays[k], dtype=np.asarray(getattr(algo, k)).dtype))
        restore_counters(algo, meta)
        return algo

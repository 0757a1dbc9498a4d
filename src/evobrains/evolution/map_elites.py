"""MAP-Elites with Iso+LineDD variation and archive re-evaluation, for deceptive, noisy tasks.

Mouret, J.-B. & Clune, J. (2015). Illuminating search spaces by mapping elites. arXiv:1504.04909.
Vassiliades, V. & Mouret, J.-B. (2018). Discovering the elite hypervolume by leveraging
interspecies correlation (Iso+LineDD). GECCO '18.

The archive is a grid over behaviour descriptors, each in [0, 1]; a cell keeps the fittest
genome whose descriptors fall in it. A generation asks for ``population`` children, each
``x_i + iso_sigma * range * N(0, I) + line_sigma * (x_j - x_i) * N(0, 1)`` for two elites
drawn uniformly, clipped to the genome's box. A child enters its cell when the cell is empty
or the child is fitter. Stepping stones the objective alone would discard (for Capi & Doya's
foraging: controllers that alternate at the nest but score little) stay in the archive, so
the search can climb from them.

Noisy fitness keeps lucky elites (a child scored on a few lucky episodes beats the true
best of its cell). With ``reevaluate`` > 0, that share of each generation's rows re-scores
random elites on fresh episodes; an elite's fitness is then the mean of all its scores
(``counts`` of them), so luck washes out of the cells that matter.

``tell(fitness, descriptors)``: the algorithm needs the descriptors (``wants_descriptors``);
the evaluator gives them (``Problem.evaluate_descriptors``). State is plain arrays plus the
generator's state, so a run resumes bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..genome import GenomeLayout
from ..params import Interval, Params, param
from .base import EvalRequest, GenerationStats

__all__ = ["MapElitesParams", "MapElites"]


@dataclass(frozen=True)
class MapElitesParams(Params):
    """The ``[map_elites]`` table."""

    bins: int = param(20, Interval(int, 2, 1000), "cells per descriptor axis")
    descriptors: int = param(2, Interval(int, 1, 3), "behaviour descriptors (axes), each in [0, 1]")
    initial: int = param(1000, Interval(int, 1, 10_000_000), "random genomes in generation 0")
    iso_sigma: float = param(
        0.01, Interval(float, 0, None), "isotropic mutation sd, as a share of each gene's range"
    )
    line_sigma: float = param(
        0.2, Interval(float, 0, None), "sd of the step along the line to another elite"
    )
    reevaluate: float = param(
        0.1, Interval(float, 0, 1, closed="left"), "share of each generation re-scoring elites"
    )


class MapElites:
    """Ask/tell MAP-Elites (Iso+LineDD). Maximises fitness; ``population`` is the number of
    rows asked per generation, ``generations`` the number of generations after the first."""

    name = "map_elites"
    wants_descriptors = True

    def __init__(self, layout: GenomeLayout, params: MapElitesParams, *, population: int,
                 generations: int, rng: np.random.Generator) -> None:  # fmt: skip
        self.layout, self.params = layout, params
        self.population, self.generations, self.rng = population, generations, rng
        cells = params.bins**params.descriptors
        self.genomes = np.zeros((cells, layout.size))
        self.fitness = np.full(cells, -np.inf)
        self.descriptors = np.zeros((cells, params.descriptors))
        self.counts = np.zeros(cells, np.int64)  # scores averaged into fitness; 0: empty
        self.generation = 0
        self.evaluations = 0
        self.started = False
        self._pending: EvalRequest | None = None
        self._reeval: np.ndarray = np.zeros(0, np.int64)

    # -- archive ---------------------------------------------------------------------------
    def cell_of(self, descriptors: np.ndarray) -> np.ndarray:
        """(N,) cell index of descriptors (N, D) in [0, 1] (clipped; NaN counts as 0)."""
        b = self.params.bins
        d = np.nan_to_num(np.asarray(descriptors, dtype=np.float64), nan=0.0)
        idx = np.clip((d * b).astype(np.int64), 0, b - 1)
        return np.ravel_multi_index(idx.T, (b,) * self.params.descriptors)

    @property
    def filled(self) -> np.ndarray:
        return np.flatnonzero(self.counts > 0)

    def _insert(self, genomes: np.ndarray, fitness: np.ndarray, desc: np.ndarray) -> None:
        cells = self.cell_of(desc)
        # best child per cell first, so the order of a batch does not matter
        order = np.lexsort((-fitness, cells))
        first = np.r_[True, cells[order][1:] != cells[order][:-1]]
        for k in order[first]:
            c = cells[k]
            if self.counts[c] == 0 or fitness[k] > self.fitness[c]:
                self.genomes[c], self.fitness[c] = genomes[k], fitness[k]
                self.descriptors[c], self.counts[c] = desc[k], 1

    # -- ask / tell ------------------------------------------------------------------------
    @property
    def done(self) -> bool:
        return self.started and self._pending is None and self.generation >= self.generations

    def ask(self) -> EvalRequest:
        if self._pending is not None:
            return self._pending
        if self.done:
            raise RuntimeError("MAP-Elites has finished: no more generations to ask for")
        if not self.started:
            g = self.layout.random(self.rng, self.params.initial)
            self._pending = EvalRequest(g, np.arange(g.shape[0]), 0, 0)
            return self._pending
        p, rng, filled = self.params, self.rng, self.filled
        n_re = min(int(round(p.reevaluate * self.population)), filled.size)
        n_new = self.population - n_re
        a = self.genomes[filled[rng.integers(filled.size, size=n_new)]]
        b = self.genomes[filled[rng.integers(filled.size, size=n_new)]]
        span = self.layout.high - self.layout.low
        iso = rng.standard_normal(a.shape) * (p.iso_sigma * span)
        line = rng.standard_normal((n_new, 1)) * p.line_sigma * (b - a)
        children = np.clip(a + iso + line, self.layout.low, self.layout.high)
        self._reeval = np.sort(rng.choice(filled, size=n_re, replace=False))
        genomes = np.vstack([children, self.genomes[self._reeval]])
        self._pending = EvalRequest(genomes, np.arange(genomes.shape[0]), self.generation + 1, 0)
        return self._pending

    def tell(self, fitness: np.ndarray, descriptors: np.ndarray | None = None) -> GenerationStats:
        req = self._pending
        if req is None:
            raise RuntimeError("tell() without a pending ask()")
        n = req.genomes.shape[0]
        f = np.asarray(fitness, dtype=np.float64).reshape(-1)
        if descriptors is None:
            raise ValueError("descriptors: got None; allowed: (N, D) behaviour descriptors")
        d = np.asarray(descriptors, dtype=np.float64).reshape(n, -1)
        if f.shape[0] != n or d.shape[1] != self.params.descriptors:
            raise ValueError(
                f"fitness/descriptors: got {f.shape[0]} values and {d.shape} descriptors; "
                f"allowed: {n} values and ({n}, {self.params.descriptors})"
            )
        if not np.all(np.isfinite(f)):
            raise ValueError("fitness: values must be finite")
        self._pending = None
        self.evaluations += n
        n_re = self._reeval.size
        if n_re:  # running means of the re-scored elites; they stay in their cells
            c = self._reeval
            k = self.counts[c]
            self.fitness[c] = (self.fitness[c] * k + f[n - n_re :]) / (k + 1)
            self.counts[c] = k + 1
        self._insert(req.genomes[: n - n_re], f[: n - n_re], d[: n - n_re])
        self._reeval = np.zeros(0, np.int64)
        if self.started:
            self.generation += 1
        self.started = True
        return self.stats()

    def stats(self) -> GenerationStats:
        f = self.fitness[self.filled]
        return GenerationStats(self.generation, self.evaluations, float(f.max()),
                               float(f.mean()), float(f.std()))  # fmt: skip

    def best(self) -> tuple[np.ndarray, float]:
        c = self.filled[int(np.argmax(self.fitness[self.filled]))]
        return self.genomes[c].copy(), float(self.fitness[c])

    def elites(self) -> dict[str, np.ndarray]:
        """The filled cells: ``cell``, ``genomes``, ``fitness``, ``descriptors``, ``counts``."""
        c = self.filled
        out = {
            k: getattr(self, k)[c].copy() for k in ("genomes", "fitness", "descriptors", "counts")
        }
        return {"cell": c, **out}

    # -- checkpoint ------------------------------------------------------------------------
    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Plain arrays and JSON-able scalars; only between generations."""
        if self._pending is not None:
            raise RuntimeError("state() is only defined between generations")
        arrays = {
            k: getattr(self, k).copy() for k in ("genomes", "fitness", "descriptors", "counts")
        }
        meta = {
            "algorithm": self.name,
            "generation": self.generation,
            "evaluations": self.evaluations,
            "started": self.started,
            "rng": self.rng.bit_generator.state,
        }
        return arrays, meta

    @classmethod
    def from_state(cls, layout: GenomeLayout, params: MapElitesParams,
                   arrays: dict[str, np.ndarray], meta: dict[str, Any], *, population: int,
                   generations: int) -> MapElites:  # fmt: skip
        if meta.get("algorithm") != cls.name:
            raise ValueError(
                f"checkpoint is of algorithm {meta.get('algorithm')!r}, not {cls.name!r}"
            )
        rng = np.random.Generator(np.random.PCG64())
        rng.bit_generator.state = meta["rng"]
        algo = cls(layout, params, population=population, generations=generations, rng=rng)
        if arrays["genomes"].shape != algo.genomes.shape:
            raise ValueError(
                f"checkpoint archive has shape {arrays['genomes'].shape}, "
                f"config expects {algo.genomes.shape}"
            )
        for k in ("genomes", "fitness", "descriptors", "counts"):
            setattr(algo, k, np.array(arrays[k], dtype=getattr(algo, k).dtype))
        algo.generation = int(meta["generation"])
        algo.evaluations = int(meta["evaluations"])
        algo.started = bool(meta["started"])
        return algo

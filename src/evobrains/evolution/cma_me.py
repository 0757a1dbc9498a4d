"""CMA-ME: MAP-Elites whose children come from CMA-ES emitters ranked by archive improvement.

Fontaine, M. C., Togelius, J., Nikolaidis, S. & Hoover, A. K. (2020). Covariance matrix
adaptation for the rapid illumination of behavior space. GECCO '20.
Hansen, N. (2016). The CMA evolution strategy: a tutorial. arXiv:1604.00772.

Each of ``emitters`` CMA-ES instances samples its share of the generation's children. They
are ranked as the improvement emitter ranks them: children that opened a new cell first,
then children that improved a cell, each group by its gain (fitness over the cell's old
elite; the fitness itself for a new cell); the top half, log-weighted, move the emitter's
mean and covariance. An emitter none of whose children entered the archive restarts at a
random elite with its initial step size. The search runs in the unit box (each gene scaled
by its bounds), so one step size serves genes of different ranges; children are clipped
into the box.

The emitters' state (means, step sizes, covariances, evolution paths, counters) is plain
arrays in the checkpoint, with the archive's, so a run resumes bit for bit. Re-scored elites
and ``tell(fitness, descriptors)`` are as in :mod:`.map_elites`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import Interval, param
from .archive import NOT_ADDED, ArchiveParams, ArchiveSearch
from .base import one_blas_thread
from .cma_es import CmaState, cma_sample, cma_update

__all__ = ["CmaMeParams", "CmaMe"]


@dataclass(frozen=True)
class CmaMeParams(ArchiveParams):
    """The ``[cma_me]`` table."""

    emitters: int = param(4, Interval(int, 1, 64), "CMA-ES improvement emitters")
    sigma0: float = param(
        0.1, Interval(float, 0, 1, closed="right"), "initial step size, share of each range"
    )


class CmaMe(ArchiveSearch):
    """Ask/tell CMA-ME. ``population`` rows per generation (children split evenly between
    the emitters, plus the re-scored elites)."""

    name = "cma_me"
    state_arrays = ("mean", "sigma", "cov", "p_sigma", "p_c", "age", "lam")

    def __init__(self, layout: object, params: CmaMeParams, *, population: int,
                 generations: int, rng: np.random.Generator) -> None:  # fmt: skip
        super().__init__(layout, params, population=population, generations=generations, rng=rng)
        E, n = params.emitters, layout.size
        self.mean = np.full((E, n), 0.5)
        self.sigma = np.full(E, params.sigma0)
        self.cov = np.repeat(np.eye(n)[None], E, axis=0)
        self.p_sigma = np.zeros((E, n))
        self.p_c = np.zeros((E, n))
        self.age = np.full(E, -1, np.int64)  # -1: not yet started at an elite
        self.lam = np.zeros(E, np.int64)  # children each emitter made this generation

    # -- unit box <-> genes -----------------------------------------------------------------
    def _to_unit(self, g: np.ndarray) -> np.ndarray:
        lo, hi = self.layout.low, self.layout.high
        return (g - lo) / (hi - lo)

    def _from_unit(self, u: np.ndarray) -> np.ndarray:
        lo, hi = self.layout.low, self.layout.high
        return lo + np.clip(u, 0.0, 1.0) * (hi - lo)

    def _restart(self, e: int) -> None:
        filled = self.archive.filled
        start = self.archive.genomes[filled[self.rng.integers(filled.size)]]
        n = self.layout.size
        self.mean[e] = self._to_unit(start)
        self.sigma[e] = self.params.sigma0
        self.cov[e] = np.eye(n)
        self.p_sigma[e] = 0.0
        self.p_c[e] = 0.0
        self.age[e] = 0

    def _new_search(self) -> None:
        self.age[:] = -1  # every emitter starts again at an elite of the new archive

    def _children(self, n: int) -> np.ndarray:
        # small dense algebra: BLAS threads only fight the kernel's (measured 5.2 s vs
        # 0.09 s per generation on 2 cores with the rollout running)
        with one_blas_thread():
            return self._sample(n)

    def _sample(self, n: int) -> np.ndarray:
        E = self.params.emitters
        self.lam[:] = n // E
        self.lam[: n % E] += 1
        out = []
        for e in range(E):
            if self.age[e] < 0:
                self._restart(e)
            s = CmaState(self.mean[e], self.sigma[e], self.cov[e], self.p_sigma[e],
                         self.p_c[e], int(self.age[e]))  # fmt: skip
            out.append(self._from_unit(cma_sample(s, int(self.lam[e]), self.rng)))
        return np.vstack(out)

    def _learn(self, children: np.ndarray, status: np.ndarray, gain: np.ndarray) -> None:
        with one_blas_thread():
            self._learn_all(children, status, gain)

    def _learn_all(self, children: np.ndarray, status: np.ndarray, gain: np.ndarray) -> None:
        start = 0
        for e in range(self.params.emitters):
            k = int(self.lam[e])
            sl = slice(start, start + k)
            start += k
            st, gn = status[sl], gain[sl]
            if np.all(st == NOT_ADDED):
                self.age[e] = -1  # restart at the next ask
                continue
            # improvement ranking: new cells first, then improved, each by gain
            order = np.lexsort((-gn, -st))
            self._update(e, self._to_unit(children[sl][order]))
            self.age[e] += 1

    def _update(self, e: int, ranked: np.ndarray) -> None:
        """One CMA-ES update of emitter ``e`` from its children, best first (Hansen 2016)."""
        s = CmaState(self.mean[e], self.sigma[e], self.cov[e], self.p_sigma[e], self.p_c[e],
                     int(self.age[e]))  # fmt: skip
        s = cma_update(s, ranked)
        self.mean[e], self.sigma[e], self.cov[e] = s.mean, s.sigma, s.cov
        self.p_sigma[e], self.p_c[e] = s.p_sigma, s.p_c

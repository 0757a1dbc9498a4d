"""CMA-ES in the unit box, ask/tell, maximising: the update that :mod:`.cma_me`'s emitters use,
alone.

Hansen, N. (2016). The CMA evolution strategy: a tutorial. arXiv:1604.00772.

:func:`cma_update` is one step of the strategy, from the children ranked best first, on plain
arrays: each emitter of :class:`.cma_me.CmaMe` makes it, and so does :class:`CmaEs`, which
tunes a start genome's genes inside their bounds (the capacity certificates' weights,
``experiments.capi_doya_2005.tuned``). The search runs in the unit box (each gene scaled by
its bounds, so one step size serves genes of different ranges); children are clipped into the
box and the update reads them clipped, as the emitters do. The state is plain arrays
(:meth:`CmaEs.state`), so a caller can checkpoint it without pickle.

:class:`CmaEs` is a tool of other code, not an algorithm of ``ALGORITHMS``, and so not an
:class:`.base.AskTell`: it searches a start genome's neighbourhood rather than a layout,
its ask returns the genes themselves and its tell takes them back with their fitness.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .base import one_blas_thread

__all__ = ["CmaState", "cma_update", "cma_sample", "CmaEs"]


class CmaState(NamedTuple):
    """One CMA-ES's state in the unit box: mean (n,), step size, covariance (n, n), the
    evolution paths of the step size and of the covariance (n,), and how many updates it
    has made."""

    mean: np.ndarray
    sigma: float
    cov: np.ndarray
    p_sigma: np.ndarray
    p_c: np.ndarray
    updates: int


def cma_update(s: CmaState, ranked: np.ndarray, *, sigma_max: float = 1.0) -> CmaState:
    """One CMA-ES update from ``ranked`` (children in the unit box, best first): the top half,
    log-weighted, move the mean; rank-one and rank-mu updates the covariance; cumulative
    step-size adaptation the step, which stays at most ``sigma_max`` (a step over the whole
    box explores nothing more)."""
    n, lam = s.mean.size, ranked.shape[0]
    mu = max(1, lam // 2)
    w = np.log(mu + 0.5) - np.log(np.arange(1, mu + 1))
    w /= w.sum()
    mueff = 1.0 / np.sum(w**2)
    cc = (4 + mueff / n) / (n + 4 + 2 * mueff / n)
    cs = (mueff + 2) / (n + mueff + 5)
    c1 = 2 / ((n + 1.3) ** 2 + mueff)
    cmu = min(1 - c1, 2 * (mueff - 2 + 1 / mueff) / ((n + 2) ** 2 + mueff))
    damps = 1 + 2 * max(0.0, np.sqrt((mueff - 1) / (n + 1)) - 1) + cs
    chi_n = np.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n**2))
    m, sig, C = s.mean, s.sigma, s.cov
    y = (ranked[:mu] - m) / sig
    yw = w @ y
    vals, vecs = np.linalg.eigh(C)
    inv_root = (vecs / np.sqrt(np.maximum(vals, 1e-300))) @ vecs.T
    ps = (1 - cs) * s.p_sigma + np.sqrt(cs * (2 - cs) * mueff) * (inv_root @ yw)
    g = s.updates + 1
    hsig = np.linalg.norm(ps) / np.sqrt(1 - (1 - cs) ** (2 * g)) / chi_n < 1.4 + 2 / (n + 1)
    pc = (1 - cc) * s.p_c + hsig * np.sqrt(cc * (2 - cc) * mueff) * yw
    rank_mu = (y * w[:, None]).T @ y
    C = (1 - c1 - cmu) * C + c1 * (np.outer(pc, pc) + (1 - hsig) * cc * (2 - cc) * C)
    C = C + cmu * rank_mu
    sigma = min(sig * np.exp((cs / damps) * (np.linalg.norm(ps) / chi_n - 1)), sigma_max)
    return CmaState(m + sig * yw, sigma, (C + C.T) / 2, ps, pc, g)


def cma_sample(s: CmaState, k: int, rng: np.random.Generator) -> np.ndarray:
    """``k`` children of ``s`` in the unit box, not yet clipped: mean + sigma * N(0, C)."""
    vals, vecs = np.linalg.eigh(s.cov)
    root = vecs * np.sqrt(np.maximum(vals, 0.0))
    z = rng.standard_normal((k, s.mean.size))
    return s.mean + s.sigma * z @ root.T


class CmaEs:
    """Ask/tell CMA-ES over genes with bounds ``low``/``high`` from ``start`` (genes), step
    ``sigma0`` (a share of each gene's range), ``population`` children an ask, maximising.

    :attr:`best` and :attr:`best_fitness` are the best genes told so far; the start itself is
    never scored here, so a caller that must not do worse than it compares the two."""

    def __init__(self, start: np.ndarray, low: np.ndarray, high: np.ndarray, *,
                 sigma0: float, population: int, rng: np.random.Generator) -> None:  # fmt: skip
        self.low, self.high = np.asarray(low, float), np.asarray(high, float)
        if np.any(self.high <= self.low):
            raise ValueError("CmaEs: every gene needs high > low")
        if population < 2:
            raise ValueError(f"CmaEs: population is {population}; allowed: >= 2")
        n = self.low.size
        u0 = (np.asarray(start, float) - self.low) / (self.high - self.low)
        self.s = CmaState(np.clip(u0, 0.0, 1.0), float(sigma0), np.eye(n), np.zeros(n),
                          np.zeros(n), 0)  # fmt: skip
        self.population, self.rng = int(population), rng
        self.best, self.best_fitness = None, -np.inf

    def _genes(self, u: np.ndarray) -> np.ndarray:
        return self.low + np.clip(u, 0.0, 1.0) * (self.high - self.low)

    def ask(self) -> np.ndarray:
        """(population, n) genes, inside the bounds."""
        with one_blas_thread():  # small dense algebra beside the compiled rollout
            return self._genes(cma_sample(self.s, self.population, self.rng))

    def tell(self, genes: np.ndarray, fitness: np.ndarray) -> None:
        """The asked ``genes`` and their ``fitness`` (higher is better; ties keep the order
        asked)."""
        fitness = np.asarray(fitness, float)
        order = np.argsort(-fitness, kind="stable")
        if fitness[order[0]] > self.best_fitness:
            self.best, self.best_fitness = genes[order[0]].copy(), float(fitness[order[0]])
        ranked = (genes[order] - self.low) / (self.high - self.low)
        with one_blas_thread():
            self.s = cma_update(self.s, ranked)

    def state(self) -> dict[str, np.ndarray]:
        """The strategy's state as plain arrays (for a checkpoint of the caller's)."""
        return {k: np.asarray(v) for k, v in self.s._asdict().items()}

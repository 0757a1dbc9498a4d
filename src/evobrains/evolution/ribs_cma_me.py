"""CMA-ME as pyribs implements it, behind the project's ask/tell interface.

Fontaine, M. C., Togelius, J., Nikolaidis, S. & Hoover, A. K. (2020). Covariance matrix
adaptation for the rapid illumination of behavior space. GECCO '20.
Tjanaka, B. et al. (2023). pyribs: a bare-bones Python library for quality diversity
optimization. GECCO '23.

The library's own parts: ``ribs.archives.GridArchive`` over the behaviour descriptors in
[0, 1]^D, ``emitters`` ``ribs.emitters.EvolutionStrategyEmitter`` (CMA-ES, ``ranker``:
pyribs' two-stage improvement ranking by default, restarted at a random elite when none of
its children entered, ``restart_rule``) and ``ribs.schedulers.Scheduler``. As in
:mod:`.cma_me`, the search runs in the unit box (each gene scaled by its bounds, so one step
size serves genes of different ranges; a child is clipped into the box, not resampled:
pyribs resamples until every coordinate is inside, which at 147 genes near the box's faces
never ends) and generation 0 fills the archive with ``initial``
random genomes; each emitter then starts at an elite of it. It needs the ``qd`` extra
(``pip install "evobrains[qd]"``).

:mod:`.cma_me` is the project's own CMA-ME: the same method, plus what the strong search
needs and pyribs does not have (re-scored elites, confirmed entries, restarts of the whole
search, a change of world during a run; :mod:`.archive`). This one is the library's, for a
reader who wants the reference implementation of the field, and for comparing the two.

**Exact resume without pickle.** pyribs keeps its state in objects, not arrays, so the
checkpoint holds what the search was told: the library's seeds, generation 0's genomes, and
every generation's fitness and descriptors (arrays; about 8 (D + 1) bytes a row). A resume
builds the same objects from those seeds and tells them the same values again: what pyribs
asks is a function of its seeded generators and of what it was told, so the replay reaches
its state bit for bit (tested), at the cost of pyribs' own ask/tell (milliseconds a
generation). pyribs' linear algebra runs under one BLAS thread, so the thread count does not
change a number.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..params import ConfigError, Interval, Options, param
from .archive import GridParams, told_values
from .base import (
    EvalRequest,
    GenerationStats,
    QualityDiversity,
    checkpoint_meta,
    generator_from,
    one_blas_thread,
    restore_counters,
)

__all__ = ["RibsCmaMeParams", "RibsCmaMe"]


@dataclass(frozen=True)
class RibsCmaMeParams(GridParams):
    """The ``[ribs_cma_me]`` table."""

    emitters: int = param(4, Interval(int, 1, 64), "pyribs EvolutionStrategyEmitters")
    sigma0: float = param(
        0.1, Interval(float, 0, 1, closed="right"), "initial step size, share of each range"
    )
    ranker: str = param(
        "2imp",
        Options(("2imp", "imp", "2rd", "rd", "obj", "2obj")),
        "pyribs' ranking of an emitter's children: two-stage improvement (CMA-ME), "
        "improvement, random direction (two-stage or not), objective (two-stage or not)",
    )
    restart_rule: str = param(
        "no_improvement",
        Options(("no_improvement", "basic")),
        "when an emitter restarts at a random elite: none of its children entered the "
        "archive, or also when its CMA-ES has converged",
    )


def _ribs() -> Any:
    try:
        import ribs.archives
        import ribs.emitters
        import ribs.schedulers
    except ImportError:
        raise ConfigError(
            "algorithm: got 'ribs_cma_me'; allowed: with pyribs installed "
            '(pip install "evobrains[qd]"), or cma_me, the project\'s own CMA-ME'
        ) from None
    return ribs


class RibsCmaMe(QualityDiversity):
    """Ask/tell CMA-ME of pyribs. ``population`` rows per generation, split evenly between
    the emitters (the first ``population % emitters`` get one more)."""

    name = "ribs_cma_me"
    first_generation = 0

    @staticmethod
    def total_dependence(params: RibsCmaMeParams) -> str:
        return ""  # nothing reads the total: a run may be continued

    def __init__(self, layout: Any, params: RibsCmaMeParams, *, population: int,
                 generations: int, rng: np.random.Generator) -> None:  # fmt: skip
        if population < params.emitters:
            raise ConfigError(
                f"population: got {population}; allowed: at least ribs_cma_me.emitters "
                f"({params.emitters}), a child per emitter"
            )
        self.layout, self.params = layout, params
        self.population, self.generations, self.rng = population, generations, rng
        self.generation = 0
        self.evaluations = 0
        self.started = False
        self._pending: EvalRequest | None = None
        self._lib = _ribs()
        # pyribs' generators: the archive's, then one per emitter, drawn once from the run's
        self.seeds = rng.integers(0, 2**63 - 1, size=params.emitters + 1, dtype=np.int64)
        n = layout.size
        self.archive = self._new_archive()
        self.scheduler: Any = None
        self.initial_genomes = np.zeros((0, n))
        self.initial_fitness = np.zeros(0)
        self.initial_descriptors = np.zeros((0, params.descriptors))
        self._told_f: list[np.ndarray] = []
        self._told_d: list[np.ndarray] = []

    def _new_archive(self) -> Any:
        D = self.params.descriptors
        return self._lib.archives.GridArchive(
            solution_dim=self.layout.size, dims=[self.params.bins] * D, ranges=[(0.0, 1.0)] * D,
            seed=int(self.seeds[0]),
        )  # fmt: skip

    # -- unit box <-> genes -----------------------------------------------------------------
    def _to_unit(self, g: np.ndarray) -> np.ndarray:
        lo, hi = self.layout.low, self.layout.high
        return np.clip((g - lo) / (hi - lo), 0.0, 1.0)

    def _from_unit(self, u: np.ndarray) -> np.ndarray:
        lo, hi = self.layout.low, self.layout.high
        return lo + np.clip(u, 0.0, 1.0) * (hi - lo)

    def _start_emitters(self) -> None:
        """Each emitter at an elite of generation 0's archive (drawn by the archive's own
        generator), its batch its share of ``population``."""
        p, E = self.params, self.params.emitters
        x0 = self.archive.sample_elites(E)["solution"]
        sizes = np.full(E, self.population // E)
        sizes[: self.population % E] += 1
        emitters = [
            self._lib.emitters.EvolutionStrategyEmitter(
                self.archive, x0=x0[e], sigma0=p.sigma0, ranker=p.ranker, es="cma_es",
                restart_rule=p.restart_rule, bounds=None,
                batch_size=int(sizes[e]), seed=int(self.seeds[e + 1]),
            )
            for e in range(E)
        ]  # fmt: skip
        self.scheduler = self._lib.schedulers.Scheduler(self.archive, emitters)

    @staticmethod
    def _measures(d: np.ndarray) -> np.ndarray:
        return np.clip(np.nan_to_num(d, nan=0.0), 0.0, 1.0)  # as GridArchive.cell_of reads them

    # -- ask / tell -------------------------------------------------------------------------
    def ask(self) -> EvalRequest:
        if (again := self._asked_again()) is not None:
            return again
        if not self.started:
            return self._random_start(self.params.initial)
        with one_blas_thread():
            g = self._from_unit(self.scheduler.ask())
        self._pending = EvalRequest(g, np.arange(g.shape[0]), self.generation + 1, 0)
        return self._pending

    def tell(self, fitness: np.ndarray, descriptors: np.ndarray | None = None) -> GenerationStats:
        req = self._pending
        f, d = told_values(req, fitness, descriptors, self.params.descriptors)
        self._pending = None
        self._told(req.genomes, f, d)
        return self.stats()

    def _told(self, genomes: np.ndarray | None, f: np.ndarray, d: np.ndarray) -> None:
        """What a tell changes, also what a resume replays (``genomes``: generation 0's;
        pyribs holds the later ones itself)."""
        self.evaluations += f.size
        with one_blas_thread():
            if not self.started:
                self.initial_genomes, self.initial_fitness = genomes.copy(), f.copy()
                self.initial_descriptors = d.copy()
                self.archive.add(self._to_unit(genomes), f, self._measures(d))
                self._start_emitters()
                self.started = True
                return
            self.scheduler.tell(f, self._measures(d))
        self._told_f.append(f.copy())
        self._told_d.append(d.copy())
        self.generation += 1

    def stats(self) -> GenerationStats:
        f = self.archive.data("objective")
        return GenerationStats(self.generation, self.evaluations, float(f.max()),
                               float(f.mean()), float(f.std()))  # fmt: skip

    def best(self) -> tuple[np.ndarray, float]:
        e = self.archive.best_elite
        return self._from_unit(np.asarray(e["solution"])), float(e["objective"])

    def elites(self) -> dict[str, np.ndarray]:
        """The filled cells, as :meth:`.archive.GridArchive.elites` gives them (``counts``:
        1, one score each)."""
        data = self.archive.data(["index", "solution", "objective", "measures"])
        order = np.argsort(data["index"], kind="stable")
        return {
            "cell": np.asarray(data["index"])[order].astype(np.int64),
            "genomes": self._from_unit(np.asarray(data["solution"])[order]),
            "fitness": np.asarray(data["objective"], dtype=np.float64)[order],
            "descriptors": np.asarray(data["measures"], dtype=np.float64)[order],
            "counts": np.ones(order.size, np.int64),
        }

    def candidates(self, k: int) -> np.ndarray:
        """The ``k`` fittest elites, fittest first (the held-out selection's candidates)."""
        e = self.elites()
        return e["genomes"][np.argsort(-e["fitness"], kind="stable")[:k]].copy()

    # -- checkpoint -------------------------------------------------------------------------
    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Plain arrays and JSON-able scalars; only between generations."""
        if self._pending is not None:
            raise RuntimeError("state() is only defined between generations")
        n, D = self.population, self.params.descriptors
        arrays = {
            "seeds": self.seeds.copy(),
            "initial_genomes": self.initial_genomes.copy(),
            "initial_fitness": self.initial_fitness.copy(),
            "initial_descriptors": self.initial_descriptors.copy(),
            "told_fitness": np.array(self._told_f).reshape(-1, n),
            "told_descriptors": np.array(self._told_d).reshape(-1, n, D),
        }
        return arrays, checkpoint_meta(self)

    @classmethod
    def from_state(cls, layout: Any, params: RibsCmaMeParams, arrays: dict[str, np.ndarray],
                   meta: dict[str, Any], *, population: int,
                   generations: int) -> RibsCmaMe:  # fmt: skip
        algo = cls(layout, params, population=population, generations=generations,
                   rng=generator_from(cls, meta))  # fmt: skip
        algo.rng = generator_from(cls, meta)  # as checkpointed: __init__ drew the seeds from it
        algo.seeds = np.array(arrays["seeds"], dtype=np.int64)
        if algo.seeds.shape != (params.emitters + 1,):
            raise ValueError(
                f"checkpoint seeds have shape {algo.seeds.shape}, expected "
                f"({params.emitters + 1},): written with another number of emitters"
            )
        algo.archive = algo._new_archive()
        tf, td = arrays["told_fitness"], arrays["told_descriptors"]
        D = params.descriptors
        if tf.shape[1:] != (population,) or td.shape != (tf.shape[0], population, D):
            raise ValueError(
                f"checkpoint told_fitness and told_descriptors have shapes {tf.shape} and "
                f"{td.shape}, expected (G, {population}) and (G, {population}, {D})"
            )
        if bool(meta["started"]):
            g0 = np.array(arrays["initial_genomes"], dtype=np.float64)
            algo._told(g0, np.array(arrays["initial_fitness"]),
                       np.array(arrays["initial_descriptors"]))  # fmt: skip
            for f, d in zip(tf, td, strict=True):
                with one_blas_thread():
                    algo.scheduler.ask()  # the same children, asked again
                algo._told(None, np.array(f), np.array(d))
        restore_counters(algo, meta)
        if algo.generation != tf.shape[0]:
            raise ValueError(
                f"checkpoint generation {algo.generation} but {tf.shape[0]} generations told"
            )
        return algo

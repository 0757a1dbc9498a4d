"""What every algorithm shares: the declared ask/tell interface (:class:`AskTell`, and
:class:`QualityDiversity` for a tell with descriptors), the evaluation request and
per-generation statistics."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar, Self

import numpy as np
from threadpoolctl import ThreadpoolController

from .. import seeding
from ..seeding import generator_from_state

__all__ = [
    "AskTell",
    "EvalRequest",
    "GenerationStats",
    "PopulationCheckpoint",
    "QualityDiversity",
    "checkpoint_meta",
    "one_blas_thread",
    "generator_from",
    "population_stats",
    "restore_counters",
]


_BLAS: list[ThreadpoolController] = []


def one_blas_thread() -> Any:
    """A context with one BLAS thread, for an algorithm's small dense algebra: BLAS threads
    only fight the kernel's for the cores, and one thread makes the numbers the same
    whatever the machine's. The libraries are looked up once, at the first call (a lookup,
    as ``threadpool_limits`` makes at each, costs about 4 ms)."""
    if not _BLAS:
        _BLAS.append(ThreadpoolController())
    return _BLAS[0].limit(limits=1)


@dataclass(frozen=True)
class EvalRequest:
    """Rows an algorithm wants evaluated.

    ``genomes`` is ``(M, G)``; ``ids`` are the rows' stable identities within the
    generation (population indices), which with ``generation`` and ``phase`` seed the
    episodes (:func:`evobrains.seeding.episode_seeds`). ``M`` may be 0.

    ``seed_keys`` ``(M, 2)`` int64, when given, are the (phase, id) that seed each row's
    episodes instead: a row whose evaluation an algorithm put off into a later batch keeps
    the seeds of the batch it would have been in, so its fitness is the same value.
    """

    genomes: np.ndarray
    ids: np.ndarray
    generation: int
    phase: int
    seed_keys: np.ndarray | None = None

    def seed_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """(ids, phases), each (M,) int64: what seeds each asked row's episodes (with
        ``generation``), for :func:`evobrains.evaluate_genomes`'s ``ids`` and ``phase``."""
        if self.seed_keys is None:
            ids = np.asarray(self.ids, dtype=np.int64).reshape(-1)
            return ids, np.full(ids.size, self.phase, dtype=np.int64)
        keys = np.asarray(self.seed_keys, dtype=np.int64).reshape(-1, 2)
        return keys[:, 1].copy(), keys[:, 0].copy()

    def episode_seeds(self, seed: int, episodes: int) -> np.ndarray:
        """(M, episodes) uint64: the episode seeds of the asked rows in run ``seed``."""
        if self.seed_keys is None:
            return seeding.episode_seeds(
                seed, self.generation, self.ids, episodes, phase=self.phase
            )
        ids, phases = self.seed_rows()
        return seeding.episode_seeds(seed, self.generation, ids, episodes, phase=phases)


@dataclass(frozen=True)
class GenerationStats:
    generation: int
    evaluations: int
    best: float
    mean: float
    std: float


def population_stats(generation: int, evaluations: int, fitness: np.ndarray) -> GenerationStats:
    """Best, mean and standard deviation: numpy's ``mean`` and ``std`` operation for
    operation (the same pairwise sums, so the same bits), without their wrappers, which cost
    more than the arithmetic on a population of hundreds (once a generation)."""
    f = np.asarray(fitness, dtype=np.float64).reshape(-1)
    mean = np.add.reduce(f) / f.size
    d = f - mean
    std = math.sqrt(np.add.reduce(d * d) / f.size)
    return GenerationStats(generation, evaluations, float(f.max()), float(mean), std)


def checkpoint_meta(algo: AskTell) -> dict[str, Any]:
    """The JSON-able scalars every algorithm's checkpoint holds: name, counters, generator."""
    return {
        "algorithm": algo.name,
        "generation": algo.generation,
        "evaluations": algo.evaluations,
        "started": algo.started,
        "rng": algo.rng.bit_generator.state,
    }


def generator_from(cls: Any, meta: dict[str, Any]) -> np.random.Generator:
    """The checkpointed generator, after checking the checkpoint is of algorithm ``cls``."""
    if meta.get("algorithm") != cls.name:
        raise ValueError(f"checkpoint is of algorithm {meta.get('algorithm')!r}, not {cls.name!r}")
    return generator_from_state(meta["rng"])


def restore_counters(algo: AskTell, meta: dict[str, Any]) -> None:
    algo.generation = int(meta["generation"])
    algo.evaluations = int(meta["evaluations"])
    algo.started = bool(meta["started"])


class AskTell(ABC):
    """The declared interface of every algorithm of ``ALGORITHMS``, and its ask/tell
    bookkeeping: ``ask`` returns its pending request again until ``tell`` (so a caller may
    ask twice), and a finished search refuses to ask.

    A caller drives it so (``runs/runner.py`` does, with checkpoints between generations)::

        while not algo.done:
            req = algo.ask()
            fitness = evaluate(req.genomes, req.episode_seeds(seed, episodes)).mean(axis=1)
            stats = algo.tell(fitness)  # None: the generation is not complete yet
            if stats is not None:
                arrays, meta = algo.state()  # a checkpoint; from_state resumes it

    Nothing is evaluated inside, so any evaluator or backend can serve it. A subclass that
    leaves out one of the abstract methods cannot be instantiated. An algorithm whose tell
    also takes behaviour descriptors derives from :class:`QualityDiversity` instead.
    """

    name: ClassVar[str]  # its key in ALGORITHMS, and in its checkpoints
    first_generation: ClassVar[int]  # the label of the first generation's metrics row
    layout: Any
    rng: np.random.Generator
    generation: int
    generations: int
    evaluations: int
    started: bool
    _pending: EvalRequest | None

    @abstractmethod
    def ask(self) -> EvalRequest:
        """The rows to evaluate next: an :class:`EvalRequest` of genomes ``(M, G)`` float64
        within the layout's bounds, their ids, generation and phase (which seed their
        episodes); ``M`` may be 0. The same request again until :meth:`tell`; a finished
        search (:attr:`done`) raises RuntimeError."""

    @abstractmethod
    def tell(self, fitness: np.ndarray) -> GenerationStats | None:
        """The fitness ``(M,)`` of the asked rows, in their order (higher is better; each the
        mean over the row's episodes; finite). Returns the generation's statistics when the
        tell completes a generation, None when the generation asks for more rows first (GAOT's
        evaluations within a cycle, an archive rebuilt in a new world). Without a pending ask
        it raises RuntimeError; with a wrong count or non-finite values, ValueError."""

    @abstractmethod
    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """The checkpoint, only between generations (RuntimeError otherwise): plain arrays
        (an npz's content, no objects) and JSON-able scalars (:func:`checkpoint_meta`: name,
        counters, the generator's state), together everything that decides what the search
        does next."""

    @classmethod
    @abstractmethod
    def from_state(
        cls,
        layout: Any,
        params: Any,
        arrays: dict[str, np.ndarray],
        meta: dict[str, Any],
        *,
        population: int,
        generations: int,
    ) -> Self:
        """The inverse of :meth:`state`: the algorithm built from the config's layout, params,
        population and generations and one checkpoint of it, which asks and tells from there
        on bit for bit as the one checkpointed would have. ValueError (or KeyError) when the
        checkpoint is of another algorithm or does not fit the config."""

    @abstractmethod
    def best(self) -> tuple[np.ndarray, float]:
        """The fittest genome so far and its (stored) fitness."""

    @staticmethod
    def total_dependence(params: Any) -> str:
        """Why a run cannot be continued past its ``generations`` to the result a longer run
        gives ('' when it can). Unless an algorithm says otherwise, it may read its total."""
        return "may read its total"

    @property
    def done(self) -> bool:
        return self.started and self._pending is None and self.generation >= self.generations

    def _random_start(self, n: int) -> EvalRequest:
        """Generation 0 of an archive search: ``n`` random genomes, pending."""
        g = self.layout.random(self.rng, n)
        self._pending = EvalRequest(g, np.arange(g.shape[0]), 0, 0)
        return self._pending

    def _asked_again(self) -> EvalRequest | None:
        """The pending request, or None when a new one is due; a finished search raises."""
        if self._pending is not None:
            return self._pending
        if self.done:
            raise RuntimeError(f"{self.name} has finished: no more generations to ask for")
        return None


class QualityDiversity(AskTell):
    """The quality-diversity extension: an algorithm whose :meth:`tell` also takes the rows'
    behaviour descriptors (MAP-Elites, CMA-ME, pyribs' CMA-ME). The runner asks the evaluator
    for them when ``isinstance(algo, QualityDiversity)``, and a run of one needs a task that
    gives descriptors. Its :meth:`candidates` are what the run's held-out selection
    re-scores."""

    @abstractmethod
    def tell(
        self, fitness: np.ndarray, descriptors: np.ndarray | None = None
    ) -> GenerationStats | None:
        """The fitness ``(M,)`` and behaviour descriptors ``(M, D)`` (each in [0, 1]; NaN
        reads as 0) of the asked rows, in their order. ``descriptors`` is required: None
        raises ValueError (its default keeps the signature of :meth:`AskTell.tell`). Returns
        as :meth:`AskTell.tell` does."""

    @abstractmethod
    def candidates(self, k: int) -> np.ndarray:
        """The ``k`` fittest elites of each search, fittest first, ``(<= k * searches, G)``."""


class PopulationCheckpoint(AskTell):
    """Checkpointing shared by the population algorithms: the state between generations is
    the population, its stored fitness, the counters and the generator's state."""

    pop: np.ndarray
    fitness: np.ndarray

    def _take_fitness(self, fitness: np.ndarray) -> tuple[EvalRequest, np.ndarray]:
        """The pending request and its checked fitness; clears the request."""
        req = getattr(self, "_pending", None)
        if req is None:
            raise RuntimeError("tell() without a pending ask()")
        f = np.asarray(fitness, dtype=np.float64).reshape(-1)
        if f.shape[0] != req.ids.shape[0]:
            raise ValueError(f"fitness: got {f.shape[0]} values for {req.ids.shape[0]} rows")
        if not np.all(np.isfinite(f)):
            raise ValueError("fitness: values must be finite")
        self._pending = None
        self.evaluations += f.size
        return req, f

    def _first_generation(self, f: np.ndarray) -> GenerationStats:
        self.fitness[:] = f
        self.started = True
        return population_stats(self.generation, self.evaluations, self.fitness)

    def _between_generations(self) -> bool:
        return getattr(self, "_pending", None) is None

    def best(self) -> tuple[np.ndarray, float]:
        i = int(np.argmax(self.fitness))
        return self.pop[i].copy(), float(self.fitness[i])

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Plain arrays and JSON-able scalars; only between generations."""
        if not self._between_generations():
            raise RuntimeError("state() is only defined between generations")
        arrays = {"population": self.pop.copy(), "fitness": self.fitness.copy()}
        return arrays, checkpoint_meta(self)

    @classmethod
    def from_state(
        cls,
        layout: Any,
        params: Any,
        arrays: dict[str, np.ndarray],
        meta: dict[str, Any],
        *,
        population: int,
        generations: int,
    ) -> Self:
        """The population, its stored fitness, the counters and the generator, as
        checkpointed (:meth:`AskTell.from_state`)."""
        rng = generator_from(cls, meta)
        algo = cls(layout, params, population=population, generations=generations, rng=rng)
        if arrays["population"].shape != (population, layout.size):
            raise ValueError(
                f"checkpoint population has shape {arrays['population'].shape}, "
                f"config expects {(population, layout.size)}"
            )
        algo.pop = np.array(arrays["population"], dtype=np.float64)
        algo.fitness = np.array(arrays["fitness"], dtype=np.float64)
        restore_counters(algo, meta)
        algo._restored()
        return algo

    def _restored(self) -> None:
        """What a subclass does once its checkpointed state is back (GAOT: freezes it)."""

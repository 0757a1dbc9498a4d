"""GAOT's generational real-valued GA, with ask/tell so that evaluation lives outside it.

Houck, C. R., Joines, J. A. & Kay, M. G. (1995). A genetic algorithm for function
optimization: a Matlab implementation (GAOT). Used with the Table 1 settings by Capi, G. &
Doya, K. (2005), Evolution of neural architecture fitting environmental dynamics, Adaptive
Behavior 13(1).

One reproduction cycle, as GAOT's ``ga.m`` runs it (docs/fidelity.md, the GAOT section):

1. remember the best row; 2. normalized geometric selection builds a full mating population;
3. crossovers in list order (arithmetic, heuristic, simple), each call on two rows drawn with
replacement, children overwriting those rows; 4. mutations in list order (boundary,
multi-non-uniform, non-uniform, uniform), each on one random row; 5. lazy evaluation: only
changed rows are evaluated (a child equal to a parent keeps that parent's fitness); 6. the
remembered best replaces the worst row.

GAOT evaluates each child the moment it is made; the only operator that reads fitness is
the heuristic crossover, which may pick a child of the arithmetic crossover or of an
earlier heuristic call. So a cycle asks for evaluations in batches: the stale rows before
any heuristic call whose parents include one (phase 2 + the call's index), then all the
rest (phase 1). The results are those of GAOT's one-at-a-time order.

The children of the arithmetic crossover are seeded as a batch of their own (phase 0: the
rows changed before the heuristic crossover, when it runs), as GAOT's order asks, but they
are evaluated only when a heuristic call reads one (about 2 % of the paper's cycles) or else
with the rest (``EvalRequest.seed_keys``): the same fitness in one call of the rollout
instead of two, and none for a child overwritten before the end of its cycle.

The cycle's arithmetic runs compiled (:mod:`.gaot_head`: selection, arithmetic and heuristic
crossovers; :mod:`.gaot_tail`: simple crossovers, mutations), the batching between its
phases here; ``compiled=False`` runs :mod:`.operators` instead, the reference it is tested
against (the same numbers).

Generation counting is GAOT's: the initial population is generation 1 and ``generations``
(maxGen) = 100 runs 99 cycles; operators see gen = 1..99.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..genome import GenomeLayout
from ..params import Boolean, Derived, Interval, ListOf, Params, param
from . import operators as ops
from .base import (
    EvalRequest,
    GenerationStats,
    PopulationCheckpoint,
    checkpoint_meta,
    population_stats,
)
from .gaot_head import begin_cycle, heuristic_calls, rank_weights, rest_of_cycle, whole_cycle
from .gaot_tail import NO_MASKS
from .selection import norm_geom_select

__all__ = ["GaotParams", "GaotGA"]

MAX_CALLS = 1_000_000  # operator calls (and heuristic retries) per generation
_count = Interval(int, 0, MAX_CALLS)


def _calls(pair: tuple) -> object:
    """The calls of a [calls, b] mutation as the integer the operators loop over (a
    fractional count stays as it is, and is refused)."""
    return int(pair[0]) if float(pair[0]).is_integer() else pair[0]


def _normaliser(selection_q: float, population: int) -> float:
    return 1.0 - (1.0 - selection_q) ** population


@dataclass(frozen=True)
class GaotParams(Params):
    """GAOT options; the defaults are Capi & Doya's Table 1."""

    selection_q: float = param(
        0.08, Interval(float, 0, 1, closed="neither"), "normGeomSelect: P(best)"
    )
    arith_xover: int = param(2, _count, "arithmetic crossover calls per generation")
    heuristic_xover: tuple = param(
        (2, 3), ListOf(_count, length=2), "[calls, retries] of heuristic crossover"
    )
    simple_xover: int = param(2, _count, "one-point crossover calls per generation")
    boundary_mutation: int = param(4, _count, "boundary mutation calls per generation")
    multi_nonunif_mutation: tuple = param(
        (6, 3.0),
        ListOf(Interval(float, 0, None), length=2),
        "[calls, shape b] of multi-non-uniform mutation (Gmax = generations)",
    )
    nonunif_mutation: tuple = param(
        (4, 3.0),
        ListOf(Interval(float, 0, None), length=2),
        "[calls, shape b] of non-uniform mutation (Gmax = generations)",
    )
    unif_mutation: int = param(4, _count, "uniform mutation calls per generation")
    functional_mutation: bool = param(
        True, Boolean(), "mutations touch only genes the phenotype uses (Capi & Doya 2.2)"
    )
    elitism: bool = param(True, Boolean(), "the previous best replaces the worst row")
    reevaluate: bool = param(
        False, Boolean(), "beyond GAOT: re-evaluate every row (and the elite) every generation"
    )

    # normGeomSelect's P(rank k) = q' (1 - q)^(k-1), q' = q / (1 - (1 - q)^N): a q so small
    # that 1 - q rounds to 1 leaves no normaliser (population is the run's, check_derived)
    derived = (
        *(
            Derived(
                f"{name} calls",
                f"{name}[0]",
                (name,),
                _calls,
                _count,
            )
            for name in ("multi_nonunif_mutation", "nonunif_mutation")
        ),
        Derived(
            "selection normaliser",
            "1 - (1 - selection_q) ** population",
            ("selection_q", "population"),
            _normaliser,
            Interval(float, 0, 1, closed="right"),
        ),
        Derived(
            "best row's selection probability",
            "selection_q / (1 - (1 - selection_q) ** population)",
            ("selection_q", "population"),
            lambda selection_q, population: selection_q / _normaliser(selection_q, population),
            Interval(float, 0, None, closed="neither"),  # 1 (+ rounding) for one row
        ),
    )


class GaotGA(PopulationCheckpoint):
    """Ask/tell GAOT GA on a genome layout. Maximises fitness.

    >>> ga = GaotGA(layout, GaotParams(), population=500, generations=100,
    ...             rng=evobrains.seeding.generator(seed))
    >>> while not ga.done:
    ...     req = ga.ask()
    ...     ga.tell(evaluate(req.genomes))
    """

    name = "gaot"
    first_generation = 1  # GAOT counts the initial population as generation 1

    @staticmethod
    def total_dependence(params: GaotParams) -> str:
        """Why a run cannot be continued past its ``generations`` to the result of a longer
        run ('' when it can): GAOT's non-uniform mutations shrink their steps with
        generation / generations."""
        if params.multi_nonunif_mutation[0] > 0 or params.nonunif_mutation[0] > 0:
            return "scales its non-uniform mutations' steps by generation / generations"
        return ""

    def __init__(
        self,
        layout: GenomeLayout,
        params: GaotParams,
        *,
        population: int,
        generations: int,
        rng: np.random.Generator,
        compiled: bool = True,
    ) -> None:
        """``compiled``: the cycle through the compiled kernels of :mod:`.gaot_head`
        (selection, arithmetic and heuristic crossovers) and :func:`.gaot_tail.cycle_tail`
        (simple crossovers, mutations; it runs in Python where the layout's masks cannot be
        tabulated); False: all of it through the Python operators, its reference (the same
        numbers)."""
        params.check_derived(population=population)  # the selection probabilities
        self.layout, self.params = layout, params
        self.population, self.generations, self.rng = population, generations, rng
        self.low, self.high = layout.low, layout.high
        self.pop = np.empty((population, layout.size))
        self.fitness = np.full(population, np.nan)
        self.generation = 1  # GAOT's gen counter: the label of the current population
        self.evaluations = 0
        self.started = False
        self._pending: EvalRequest | None = None
        self._cycle: dict[str, Any] | None = None
        self.compiled = compiled
        self._tail_masks = self._compiled_masks() if compiled else None
        p = params
        self._tail_counts = (
            np.array([p.simple_xover, p.boundary_mutation, p.multi_nonunif_mutation[0],
                      p.nonunif_mutation[0], p.unif_mutation], dtype=np.int64),
            np.array([p.multi_nonunif_mutation[1], p.nonunif_mutation[1]]),
        )  # fmt: skip
        self._weights = rank_weights(params.selection_q, population) if compiled else None

    # -- public interface ------------------------------------------------------------------
    def ask(self) -> EvalRequest:
        """The rows to evaluate next (possibly none). Idempotent until ``tell``."""
        if (again := self._asked_again()) is not None:
            return again
        if not self.started:
            self.pop[:] = self.layout.random(self.rng, self.population)
            ids = np.arange(self.population)
            self._pending = EvalRequest(self.pop.copy(), ids, self.generation, 0)
            return self._pending
        self._begin_cycle()
        return self._pending  # type: ignore[return-value]

    def tell(self, fitness: np.ndarray) -> GenerationStats | None:
        """Fitness of the asked rows. Returns the generation's stats when it completes."""
        req, f = self._take_fitness(fitness)
        if not self.started:
            stats = self._first_generation(f)
            self._freeze()
            return stats
        cyc = self._cycle
        assert cyc is not None
        self._store(req.ids, f)
        if req.phase != 1:  # children evaluated before a heuristic crossover reads them
            self._second_half()
            return None
        return self._finish_cycle()

    # -- the cycle ---------------------------------------------------------------------------
    def _store(self, ids: np.ndarray, f: np.ndarray) -> None:
        cyc = self._cycle
        assert cyc is not None
        ids = np.asarray(ids)
        rows = ids != self.population  # the others: the re-measured elite
        if not rows.all():
            cyc["best_f"] = float(f[~rows][-1])
        cyc["fit"][ids[rows]] = f[rows]
        cyc["stale"][ids[rows]] = False

    def _begin_cycle(self) -> None:
        p, rng = self.params, self.rng
        b = int(np.argmax(self.fitness))
        cyc: dict[str, Any] = {"best_x": self.pop[b].copy(), "best_f": float(self.fitness[b])}
        self._cycle = cyc
        keyed = p.heuristic_xover[0] > 0  # GAOT scores them before any heuristic call could
        if self.compiled:
            # heuristic calls done, then the pair a mid-cycle batch interrupted (-1: none)
            cyc["progress"] = np.array([0, -1, -1], dtype=np.int64)
            if self._tail_masks is not None:  # the whole cycle in one compiled call
                calls, retries = p.heuristic_xover
                (cyc["pop"], cyc["fit"], cyc["stale"], cyc["key"], phase, fresh) = whole_cycle(
                    self.pop, self.fitness, self._weights, rng, p.arith_xover, keyed,
                    self.low, self.high, int(calls), int(retries), cyc["progress"],
                    *self._tail_args(), *self._tail_masks,
                )  # fmt: skip
                self._after_heuristics(int(phase), bool(fresh))
                return
            cyc["pop"], cyc["fit"], cyc["stale"], cyc["key"] = begin_cycle(
                self.pop, self.fitness, self._weights, rng, p.arith_xover, keyed
            )
            self._second_half()
            return
        cyc["heuristic_done"], cyc["pair"] = 0, None
        sel = norm_geom_select(self.fitness, p.selection_q, rng)
        cyc["pop"] = self.pop[sel]  # fancy indexing: new arrays already
        cyc["fit"] = self.fitness[sel]
        cyc["stale"] = np.zeros(self.population, dtype=bool)
        # (phase, id) whose episodes score a stale row; phase -1: the batch it lands in
        cyc["key"] = np.stack([np.full(self.population, -1), np.arange(self.population)], 1)
        for _ in range(p.arith_xover):
            a, c = self._two_rows()
            ca, cc = ops.arith_xover(cyc["pop"][a], cyc["pop"][c], rng)
            self._put_children(a, c, ca, cc)
        if keyed:
            ids = np.flatnonzero(cyc["stale"])
            cyc["key"][ids, 0] = 0
        self._second_half()

    def _second_half(self) -> None:
        p, rng, cyc = self.params, self.rng, self._cycle
        assert cyc is not None
        calls, retries = p.heuristic_xover
        if self.compiled and self._tail_masks is not None:
            phase, fresh = rest_of_cycle(cyc["pop"], cyc["fit"], cyc["stale"], cyc["key"],
                                         self.low, self.high, rng, int(calls), int(retries),
                                         cyc["progress"], *self._tail_args(),
                                         *self._tail_masks)  # fmt: skip
            self._after_heuristics(int(phase), bool(fresh))
            return
        if self.compiled:
            phase, fresh = heuristic_calls(cyc["pop"], cyc["fit"], cyc["stale"], cyc["key"],
                                           self.low, self.high, rng, int(calls), int(retries),
                                           cyc["progress"])  # fmt: skip
        else:
            phase, fresh = self._python_heuristic_calls(calls, retries)
        if not phase:
            self._python_tail()
        self._after_heuristics(int(phase), bool(fresh))

    def _after_heuristics(self, phase: int, fresh: bool) -> None:
        """Ask for what the cycle needs next: the stale rows a heuristic call waits for
        (``phase`` > 0), or, the tail done, the generation's final batch."""
        if phase:
            # a parent is an unevaluated child: GAOT would have scored it the moment it was
            # made, so score the stale rows first (phases 2, 3, ...; the final batch keeps
            # phase 1). A deferred arithmetic child alone brings forward only the deferred
            # children: the others' batch stays
            self._ask_stale(phase, only_keyed=not fresh)
            return
        self._ask_final()

    def _tail_args(self) -> tuple:
        """The compiled tail's counts, shapes and generation counters."""
        return (*self._tail_counts, self.generation, self.generations)

    def _python_heuristic_calls(self, calls: int, retries: int) -> tuple[int, bool]:
        """The heuristic crossover calls, one at a time, until they are done ((0, False)) or a
        call's parents include a stale row: then (its batch phase, whether such a parent is
        a child not yet keyed to a batch), the pair kept for when the batch is told."""
        cyc = self._cycle
        assert cyc is not None
        while cyc["heuristic_done"] < calls:
            if cyc["pair"] is None:
                a, c = self._two_rows()
                if cyc["stale"][a] or cyc["stale"][c]:
                    cyc["pair"] = (a, c)
                    fresh = any(cyc["stale"][r] and cyc["key"][r, 0] < 0 for r in (a, c))
                    return 2 + cyc["heuristic_done"], fresh
            else:
                a, c = cyc["pair"]
                cyc["pair"] = None
            cyc["heuristic_done"] += 1
            ca, cc = ops.heuristic_xover(
                cyc["pop"][a], cyc["pop"][c], cyc["fit"][a], cyc["fit"][c],
                self.low, self.high, self.rng, retries=retries,
            )  # fmt: skip
            self._put_children(a, c, ca, cc)
        return 0, False

    def _python_tail(self) -> None:
        """The simple crossovers and the mutations, one operator call at a time."""
        p, rng, cyc = self.params, self.rng, self._cycle
        assert cyc is not None
        for _ in range(p.simple_xover):
            a, c = self._two_rows()
            ca, cc = ops.simple_xover(cyc["pop"][a], cyc["pop"][c], rng)
            self._put_children(a, c, ca, cc)
        g, gmax = self.generation, self.generations
        mutations = (
            (p.boundary_mutation, lambda x, m: ops.boundary_mutation(
                x, self.low, self.high, rng, mask=m)),
            (int(p.multi_nonunif_mutation[0]), lambda x, m: ops.multi_nonunif_mutation(
                x, self.low, self.high, g, gmax, rng, b=p.multi_nonunif_mutation[1], mask=m)),
            (int(p.nonunif_mutation[0]), lambda x, m: ops.nonunif_mutation(
                x, self.low, self.high, g, gmax, rng, b=p.nonunif_mutation[1], mask=m)),
            (p.unif_mutation, lambda x, m: ops.unif_mutation(
                x, self.low, self.high, rng, mask=m)),
        )  # fmt: skip
        for count, mutate in mutations:
            for _ in range(count):
                a = int(rng.integers(0, self.population))
                x = cyc["pop"][a]
                child = mutate(x, self._mask(x))
                if not np.array_equal(child, x):
                    cyc["pop"][a] = child
                    cyc["stale"][a] = True
                    cyc["key"][a] = (-1, a)

    def _ask_final(self) -> None:
        p, cyc = self.params, self._cycle
        assert cyc is not None
        if p.reevaluate:
            cyc["stale"][:] = True
            ids = np.arange(self.population + (1 if p.elitism else 0))
            genomes = np.vstack([cyc["pop"], cyc["best_x"][None, :]])[ids]
            self._pending = EvalRequest(genomes, ids, self.generation + 1, 1)
        else:
            self._ask_stale(1)

    def _ask_stale(self, phase: int, only_keyed: bool = False) -> None:
        """Ask for every stale row (``only_keyed``: every deferred one): batch ``phase``,
        each row seeded by its key (a deferred child keeps its own batch's seeds)."""
        cyc = self._cycle
        assert cyc is not None
        want = cyc["stale"] & (cyc["key"][:, 0] >= 0) if only_keyed else cyc["stale"]
        ids = np.flatnonzero(want)
        keys = cyc["key"][ids]
        keys[keys[:, 0] < 0, 0] = phase
        self._pending = EvalRequest(cyc["pop"][ids].copy(), ids, self.generation + 1, phase,
                                    seed_keys=keys)  # fmt: skip

    def _finish_cycle(self) -> GenerationStats:
        cyc = self._cycle
        assert cyc is not None
        pop, fit = cyc["pop"], cyc["fit"]
        if self.params.elitism:
            w = int(np.argmin(fit))
            pop[w] = cyc["best_x"]
            fit[w] = cyc["best_f"]
        self.pop, self.fitness = pop, fit
        self._freeze()
        self.generation += 1
        self._cycle = None
        return population_stats(self.generation, self.evaluations, self.fitness)

    def _freeze(self) -> None:
        """A completed generation's rows and fitness never change: each cycle breeds into
        arrays of its own. Read-only, they are the state as they are (no copy a generation;
        a write to them would be an error, not a changed checkpoint)."""
        self.pop.flags.writeable = False
        self.fitness.flags.writeable = False

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Plain arrays and JSON-able scalars; only between generations."""
        if not self._between_generations():
            raise RuntimeError("state() is only defined between generations")
        arrays = {k: v if not v.flags.writeable else v.copy()
                  for k, v in (("population", self.pop), ("fitness", self.fitness))}  # fmt: skip
        return arrays, checkpoint_meta(self)

    def _restored(self) -> None:
        if self.started:
            self._freeze()

    def _two_rows(self) -> tuple[int, int]:
        a, c = self.rng.integers(0, self.population, size=2)
        return int(a), int(c)

    def _put_children(self, a: int, c: int, ca: np.ndarray, cc: np.ndarray) -> None:
        """Children overwrite rows a and c; a child equal to a parent keeps its fitness."""
        cyc = self._cycle
        assert cyc is not None
        pop, fit, stale, key = cyc["pop"], cyc["fit"], cyc["stale"], cyc["key"]
        parents = [(pop[r].copy(), fit[r], stale[r], key[r].copy()) for r in (a, c)]
        for row, child in ((a, ca), (c, cc)):
            pop[row] = child
            for genes, f, was_stale, k in parents:
                if np.array_equal(child, genes):  # its parent's fitness, or seeds
                    fit[row], stale[row] = f, was_stale
                    key[row] = k if k[0] >= 0 else (-1, row)
                    break
            else:
                stale[row] = True
                key[row] = (-1, row)

    def _compiled_masks(self) -> tuple | None:
        """The compiled tail's masks: none to apply, the layout's table, or None when the
        layout's masks cannot be tabulated (then the Python tail runs)."""
        if not self.params.functional_mutation or self.layout.active is None:
            return NO_MASKS
        return self.layout.mask_table()

    def _mask(self, x: np.ndarray) -> np.ndarray | None:
        if not self.params.functional_mutation or self.layout.active is None:
            return None
        return self.layout.active_mask(x[None, :])[0]

    def _between_generations(self) -> bool:
        return self._pending is None and self._cycle is None

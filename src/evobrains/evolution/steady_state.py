"""Steady-state EA of Zhang et al.'s collective-learning study (sec. 4, eq. 11).

Zhang, B.-T. et al., Active learning agents (case study 2, after Hong & Zhang 1997): parents
are drawn with probability proportional to (F - Fmin)/(Fmax - Fmin); after each evaluation
round a fraction of the population (5 %) is replaced, the worst rows going. The paper names
no variation operators; they are pluggable here (GAOT's arithmetic or one-point crossover,
Gaussian, uniform or non-uniform mutation), chosen in ``docs/fidelity.md``.

The initial population is generation 0; each replacement round is one generation, so
``generations = 200`` runs 200 rounds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..genome import GenomeLayout
from ..params import Boolean, Interval, Options, Params, param
from . import operators as ops
from .base import EvalRequest, GenerationStats, PopulationCheckpoint, population_stats
from .selection import range_proportional_probabilities

__all__ = ["SteadyStateParams", "SteadyStateEA"]


@dataclass(frozen=True)
class SteadyStateParams(Params):
    replace_fraction: float = param(
        0.05, Interval(float, 0, 1, closed="right"), "share of the population replaced per round"
    )
    crossover: str = param(
        "arith", Options(("arith", "simple", "none")), "recombination of the two parents"
    )
    mutation: str = param(
        "gaussian", Options(("gaussian", "unif", "nonunif", "none")), "mutation of each child"
    )
    mutation_rate: float = param(
        0.1, Interval(float, 0, 1), "gaussian: probability that a gene is perturbed"
    )
    mutation_sigma: float = param(
        0.1, Interval(float, 0, None, closed="neither"), "gaussian: sd as a share of the range"
    )
    functional_mutation: bool = param(True, Boolean(), "mutate only genes the phenotype uses")
    reevaluate: bool = param(
        False, Boolean(), "re-evaluate the survivors every round (for noisy fitness)"
    )


class SteadyStateEA(PopulationCheckpoint):
    """Ask/tell steady-state EA. Maximises fitness."""

    name = "steady_state"
    first_generation = 0  # the initial population is generation 0

    @staticmethod
    def total_dependence(params: SteadyStateParams) -> str:
        """Why a run cannot be continued past its ``generations`` ('' when it can)."""
        if params.mutation == "nonunif":
            return "scales its non-uniform mutation's steps by generation / generations"
        return ""

    def __init__(
        self,
        layout: GenomeLayout,
        params: SteadyStateParams,
        *,
        population: int,
        generations: int,
        rng: np.random.Generator,
    ) -> None:
        self.layout, self.params = layout, params
        self.population, self.generations, self.rng = population, generations, rng
        self.low, self.high = layout.low, layout.high
        self.n_replace = max(1, int(round(params.replace_fraction * population)))
        self.pop = np.empty((population, layout.size))
        self.fitness = np.full(population, np.nan)
        self.generation = 0
        self.evaluations = 0
        self.started = False
        self._pending: EvalRequest | None = None

    def ask(self) -> EvalRequest:
        if (again := self._asked_again()) is not None:
            return again
        if not self.started:
            self.pop[:] = self.layout.random(self.rng, self.population)
            self._pending = EvalRequest(self.pop.copy(), np.arange(self.population), 0, 0)
            return self._pending
        children = self.make_children(self.n_replace)
        # children take the ids of the rows they will replace (population + k while pending)
        ids = self.population + np.arange(self.n_replace)
        genomes = children
        if self.params.reevaluate:
            ids = np.concatenate([np.arange(self.population), ids])
            genomes = np.vstack([self.pop, children])
        self._pending = EvalRequest(genomes, ids, self.generation + 1, 0)
        return self._pending

    def make_children(self, n: int) -> np.ndarray:
        p, rng = self.params, self.rng
        prob = range_proportional_probabilities(self.fitness)
        out = np.empty((n, self.layout.size))
        for k in range(n):
            a, b = rng.choice(self.population, size=2, p=prob)
            x, y = self.pop[a], self.pop[b]
            if p.crossover == "arith":
                child = ops.arith_xover(x, y, rng)[0]
            elif p.crossover == "simple":
                child = ops.simple_xover(x, y, rng)[0]
            else:
                child = x.copy()
            out[k] = self._mutate(child)
        return out

    def _mutate(self, x: np.ndarray) -> np.ndarray:
        p, rng = self.params, self.rng
        mask = None
        if p.functional_mutation and self.layout.active is not None:
            mask = self.layout.active_mask(x[None, :])[0]
        if p.mutation == "gaussian":
            hit = rng.random(x.size) < p.mutation_rate
            if mask is not None:
                hit &= mask
            step = rng.standard_normal(x.size) * p.mutation_sigma * (self.high - self.low)
            return np.clip(np.where(hit, x + step, x), self.low, self.high)
        if p.mutation == "unif":
            return ops.unif_mutation(x, self.low, self.high, rng, mask=mask)
        if p.mutation == "nonunif":
            return ops.nonunif_mutation(
                x, self.low, self.high, self.generation + 1, self.generations, rng, mask=mask
            )
        return x

    def tell(self, fitness: np.ndarray) -> GenerationStats:
        req, f = self._take_fitness(fitness)
        if not self.started:
            return self._first_generation(f)
        if self.params.reevaluate:
            self.fitness[:] = f[: self.population]
            f = f[self.population :]
        children = req.genomes[-self.n_replace :]
        worst = np.argsort(self.fitness, kind="stable")[: self.n_replace]
        self.pop[worst] = children
        self.fitness[worst] = f
        self.generation += 1
        return population_stats(self.generation, self.evaluations, self.fitness)

"""GaotGA's heuristic crossover never reads the stale fitness of a row rewritten earlier in
the same generation (GAOT evaluates every child at once)."""

import numpy as np
import pytest

from evobrains.evolution import GaotGA, GaotParams
from evobrains.genome import GenomeLayout, Segment


def _run_one_generation(pop: np.ndarray, seed: int, compiled: bool) -> tuple[np.ndarray, list]:
    lay = GenomeLayout((Segment("x", (1,), 0.0, 10_000.0),))
    params = GaotParams(
        arith_xover=0, heuristic_xover=(60, 3), simple_xover=0, boundary_mutation=0,
        multi_nonunif_mutation=(0, 3.0), nonunif_mutation=(0, 3.0), unif_mutation=0,
        elitism=False,
    )  # fmt: skip
    ga = GaotGA(lay, params, population=pop.shape[0], generations=2,
                rng=np.random.default_rng(seed), compiled=compiled)  # fmt: skip
    req = ga.ask()
    ga.pop[:] = pop  # the test's population, fitness equal to the value
    ga.tell(pop[:, 0].copy())
    asks = []
    while not ga.done:
        req = ga.ask()
        asks.append(req)
        ga.tell(req.genomes[:, 0].copy())
    return ga.pop[:, 0], asks


@pytest.mark.parametrize("compiled", [True, False])
def test_every_heuristic_child_beats_the_600s(compiled):
    for seed in range(20):
        pop = np.array([[400.0]] * 6 + [[600.0]] * 6)
        values, asks = _run_one_generation(pop, seed, compiled)
        children = values[(values != 400.0) & (values != 600.0)]
        assert children.size > 0
        # a child extrapolates from the worse parent through the better one: from evaluated
        # parents every child lies above 600; a stale 600 read for a 900 child gives < 600
        assert np.all(children > 600.0), (seed, np.sort(children))
        assert any(a.phase >= 2 for a in asks)  # the stale rows were scored mid-generation
        assert asks[-1].phase == 1


@pytest.mark.parametrize("compiled", [True, False])
def test_stored_fitness_is_the_value_after_the_generation(compiled):
    pop = np.array([[400.0]] * 6 + [[600.0]] * 6)
    lay = GenomeLayout((Segment("x", (1,), 0.0, 10_000.0),))
    params = GaotParams(arith_xover=2, heuristic_xover=(30, 3), simple_xover=0)
    ga = GaotGA(lay, params, population=12, generations=3, rng=np.random.default_rng(1),
                compiled=compiled)  # fmt: skip
    ga.ask()
    ga.pop[:] = pop
    ga.tell(pop[:, 0].copy())
    while not ga.done:
        req = ga.ask()
        ga.tell(req.genomes[:, 0].copy())
    assert np.array_equal(ga.fitness, ga.pop[:, 0])

"""The compiled cycle of GAOT's GA (the head: selection, arithmetic and heuristic crossovers;
the tail: simple crossovers, the four mutations) against the Python operators it replaces:
the same populations, fitness, staleness, requests and generator state."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from evobrains import seeding
from evobrains.brains import BRAINS
from evobrains.evolution import GaotGA, GaotParams
from evobrains.evolution.gaot_head import rank_weights
from evobrains.evolution.selection import norm_geom_probabilities
from evobrains.genome import GenomeLayout, Segment


def _numpy_power_is_libm() -> bool:
    """numpy's power on arrays may go through SVML on AVX-512 machines; the kernel calls
    libm's pow for each gene, as numpy does for one value."""
    x = np.random.default_rng(0).random(4096)
    return bool(np.array_equal(x**3.0, np.array([math.pow(v, 3.0) for v in x])))


def _drive(layout, params, compiled, population=40, generations=25, seed=1, ties=False):
    ga = GaotGA(layout, params, population=population, generations=generations,
                rng=seeding.generator(seed), compiled=compiled)  # fmt: skip
    fit = np.random.default_rng(seed + 100)  # fitness apart from the GA's own generator
    asks = []
    while not ga.done:
        req = ga.ask()
        asks.append((req.ids.copy(), None if req.seed_keys is None else req.seed_keys.copy(),
                     req.phase))  # fmt: skip
        # ties: three values, so rank order among equal rows decides selection
        ga.tell(fit.integers(0, 3, size=len(req.ids)) if ties else fit.normal(size=len(req.ids)))
    return ga, asks


def _assert_same_asks(fast_asks, slow_asks):
    for (ia, ka, pa), (ib, kb, pb) in zip(fast_asks, slow_asks, strict=True):
        np.testing.assert_array_equal(ia, ib)
        assert pa == pb
        assert (ka is None) == (kb is None)
        if ka is not None:
            np.testing.assert_array_equal(ka, kb)


def _layouts():
    yield "lrnn", BRAINS["lrnn"].layout(7, 2, max_hidden=5, max_memory=5)
    yield "grnn", BRAINS["grnn"].layout(7, 2, max_hidden=5)
    yield "ffnn", BRAINS["ffnn"].layout(7, 2, max_hidden=5)
    yield "one gene", GenomeLayout((Segment("x", (1,), 0.0, 10.0),))
    yield "plain", GenomeLayout((Segment("x", (9,), -2.0, 3.0),))


@pytest.mark.parametrize("multi", [False, True])
@pytest.mark.parametrize("functional", [True, False])
@pytest.mark.parametrize(("name", "layout"), list(_layouts()), ids=[n for n, _ in _layouts()])
def test_compiled_tail_is_the_python_tail(name, layout, functional, multi):
    params = GaotParams(functional_mutation=functional,
                        multi_nonunif_mutation=(6, 3.0) if multi else (0, 3.0))  # fmt: skip
    fast, fast_asks = _drive(layout, params, compiled=True)
    slow, slow_asks = _drive(layout, params, compiled=False)
    if functional and layout.active is not None:
        assert fast._tail_masks is not None and fast._tail_masks[0].shape[0] > 0
    assert slow._tail_masks is None
    assert fast.rng.bit_generator.state == slow.rng.bit_generator.state
    assert fast.evaluations == slow.evaluations
    _assert_same_asks(fast_asks, slow_asks)
    np.testing.assert_array_equal(fast.fitness, slow.fitness)
    if multi and not _numpy_power_is_libm():  # last bits of numpy's SVML power
        np.testing.assert_allclose(fast.pop, slow.pop, rtol=1e-12, atol=1e-12)
    else:
        np.testing.assert_array_equal(fast.pop, slow.pop)


@pytest.mark.parametrize(
    ("population", "xovers"),
    [(40, {}), (9, {"heuristic_xover": (7, 2), "arith_xover": 4}), (1, {}),
     (6, {"heuristic_xover": (0, 3)}), (12, {"arith_xover": 0, "heuristic_xover": (5, 0)})],
)  # fmt: skip
def test_compiled_head_is_the_python_head(population, xovers):
    """Ties in fitness (selection's stable ranks), small populations where heuristic calls
    often read stale children (mid-generation batches), no or zero-retry heuristic calls."""
    layout = BRAINS["lrnn"].layout(7, 2, max_hidden=5, max_memory=5)
    params = GaotParams(multi_nonunif_mutation=(0, 3.0), **xovers)
    for ties in (True, False):
        fast, fast_asks = _drive(layout, params, True, population, 30, seed=3, ties=ties)
        slow, slow_asks = _drive(layout, params, False, population, 30, seed=3, ties=ties)
        assert fast.rng.bit_generator.state == slow.rng.bit_generator.state
        _assert_same_asks(fast_asks, slow_asks)
        np.testing.assert_array_equal(fast.fitness, slow.fitness)
        np.testing.assert_array_equal(fast.pop, slow.pop)
    if population == 9:
        assert any(phase >= 2 for _, _, phase in fast_asks)  # the mid-generation batches ran


def test_rank_weights_are_the_selection_probabilities():
    rng = np.random.default_rng(0)
    for n, q in ((1, 0.08), (7, 0.5), (500, 0.08), (64, 1e-9)):
        f = rng.integers(0, 4, size=n).astype(float)  # ties
        order = np.argsort(f, kind="stable")
        w = rank_weights(q, n)
        p = np.empty(n)
        p[order] = w[::-1]
        np.testing.assert_array_equal(p, norm_geom_probabilities(f, q))


def test_functional_masks_hold_in_the_compiled_tail():
    """Mutations alone, masked to genes 0..5 by a structure gene: the others never move."""
    from evobrains.genome import StructureKey

    def active(lay, g):
        m = np.zeros(g.shape, dtype=bool)
        n = np.clip(np.ceil(g[:, 0]), 1, 6).astype(int)
        m[:, :6] = np.arange(6)[None, :] < n[:, None]
        return m

    lay = GenomeLayout(
        (Segment("n", (1,), 0.0, 6.0, int_range=(1, 6)), Segment("x", (11,), -1.0, 1.0)),
        active=active, active_key=StructureKey(("n",)),
    )  # fmt: skip
    params = GaotParams(arith_xover=0, heuristic_xover=(0, 3), simple_xover=0)
    ga = GaotGA(lay, params, population=30, generations=20, rng=seeding.generator(5))
    req = ga.ask()
    tails = {tuple(r[6:]) for r in req.genomes}
    ga.tell(np.zeros(30))
    while not ga.done:
        req = ga.ask()
        ga.tell(np.zeros(len(req.ids)))
    assert ga._tail_masks[0].shape == (6, 12)
    for row in ga.pop:
        assert tuple(row[6:]) in tails


def test_the_mask_table_is_every_rows_mask():
    for name, lay in list(_layouts())[:3]:
        table, genes, lo, hi, start, flags = lay.mask_table()
        g = lay.random(np.random.default_rng(2), 200)
        for row in g:
            key = lay.active_key(lay, row)
            at = 0
            for c in range(genes.size):
                at = at * (hi[c] - lo[c] + 1) + key[c] - lo[c]
            for bit in key[genes.size :]:
                at = at * 2 + int(bit)
            np.testing.assert_array_equal(table[at], lay.active_mask(row[None])[0], err_msg=name)


def test_equal_layouts_share_one_mask_table():
    from evobrains.brains import lrnn

    first, again, other = lrnn.layout(), lrnn.layout(), lrnn.layout(max_memory=4)
    assert first is not again and first == again
    assert first.mask_table() is again.mask_table()
    assert other.mask_table()[0].shape[1] == other.size != first.size


@settings(max_examples=40, deadline=None)
@given(
    population=st.integers(1, 24),
    q=st.floats(0.01, 0.9),
    arith=st.integers(0, 5),
    heuristic=st.tuples(st.integers(0, 8), st.integers(0, 4)),
    simple=st.integers(0, 3),
    levels=st.integers(1, 6),
    seed=st.integers(0, 2**32 - 1),
)
def test_compiled_cycle_is_the_python_cycle_for_any_settings(population, q, arith, heuristic,
                                                              simple, levels, seed):  # fmt: skip
    """Any population size, selection pressure and crossover counts; fitness drawn from
    ``levels`` values, so ties are common (one level: every row ties)."""
    layout = GenomeLayout((Segment("x", (5,), -1.0, 2.0),))
    params = GaotParams(selection_q=q, arith_xover=arith, heuristic_xover=heuristic,
                        simple_xover=simple, multi_nonunif_mutation=(0, 3.0))  # fmt: skip
    runs = []
    for compiled in (True, False):
        ga = GaotGA(layout, params, population=population, generations=6,
                    rng=seeding.generator(seed), compiled=compiled)  # fmt: skip
        fit = np.random.default_rng(seed)
        asks = []
        while not ga.done:
            req = ga.ask()
            asks.append((req.ids.copy(), req.phase))
            ga.tell(fit.integers(0, levels, size=len(req.ids)).astype(float))
        runs.append((ga, asks))
    (fast, fa), (slow, sa) = runs
    assert len(fa) == len(sa)
    for (ia, pa), (ib, pb) in zip(fa, sa):
        np.testing.assert_array_equal(ia, ib)
        assert pa == pb
    np.testing.assert_array_equal(fast.pop, slow.pop)
    np.testing.assert_array_equal(fast.fitness, slow.fitness)
    assert fast.rng.bit_generator.state == slow.rng.bit_generator.state

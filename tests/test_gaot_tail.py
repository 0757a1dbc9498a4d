"""The compiled tail of GAOT's cycle (simple crossovers, the four mutations) against the
Python operators it replaces: the same populations, fitness, staleness and generator state."""

import math

import numpy as np
import pytest

from evobrains import seeding
from evobrains.brains import BRAINS
from evobrains.evolution import GaotGA, GaotParams
from evobrains.genome import GenomeLayout, Segment


def _numpy_power_is_libm() -> bool:
    """numpy's power on arrays may go through SVML on AVX-512 machines; the kernel calls
    libm's pow for each gene, as numpy does for one value."""
    x = np.random.default_rng(0).random(4096)
    return bool(np.array_equal(x**3.0, np.array([math.pow(v, 3.0) for v in x])))


def _drive(layout, params, compiled, population=40, generations=25, seed=1):
    ga = GaotGA(layout, params, population=population, generations=generations,
                rng=seeding.generator(seed), compiled=compiled)  # fmt: skip
    fit = np.random.default_rng(seed + 100)  # fitness apart from the GA's own generator
    asks = []
    while not ga.done:
        req = ga.ask()
        asks.append((req.ids.copy(), None if req.seed_keys is None else req.seed_keys.copy()))
        ga.tell(fit.normal(size=len(req.ids)))
    return ga, asks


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
    for (ia, ka), (ib, kb) in zip(fast_asks, slow_asks, strict=True):
        np.testing.assert_array_equal(ia, ib)
        assert (ka is None) == (kb is None)
        if ka is not None:
            np.testing.assert_array_equal(ka, kb)
    np.testing.assert_array_equal(fast.fitness, slow.fitness)
    if multi and not _numpy_power_is_libm():  # last bits of numpy's SVML power
        np.testing.assert_allclose(fast.pop, slow.pop, rtol=1e-12, atol=1e-12)
    else:
        np.testing.assert_array_equal(fast.pop, slow.pop)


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

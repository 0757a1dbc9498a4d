"""Genome layouts, functional-gene masks, decode and packing of ffnn, grnn and lrnn."""

import numpy as np
import pytest

from evobrains.brains import BRAINS, PACKED_BRAINS, BrainParams, Packing, ffnn, grnn, lrnn
from evobrains.experiments.capi_doya_2005 import driver

PAPER_LENGTHS = {"ffnn": 46, "grnn": 76, "lrnn": 147}  # Capi & Doya 2005, sec. 2.2
PAPER_BRAINS = sorted({arm.brain for arm in driver.ARMS})  # the brains the reproduction runs


def test_the_paper_gives_a_length_for_every_brain_the_reproduction_runs():
    assert set(PAPER_LENGTHS) == set(PAPER_BRAINS) <= set(PACKED_BRAINS)


@pytest.mark.parametrize("name", PAPER_BRAINS)
def test_paper_genome_lengths(name):
    assert BRAINS[name].layout(7, 2).size == PAPER_LENGTHS[name]


def test_two_tactile_lengths():
    assert ffnn.layout(6, 2).size == 41
    assert grnn.layout(6, 2).size == 71
    assert lrnn.layout(6, 2).size == 137


def _slices(lay):
    return {d["name"]: (d["start"], d["stop"], d["low"], d["high"]) for d in lay.describe()}


def test_ffnn_slices():
    assert _slices(ffnn.layout()) == {
        "w_ih": (0, 35, -10, 10),
        "w_ho": (35, 45, -10, 10),
        "n_hidden": (45, 46, 0, 5),
    }


def test_grnn_slices():
    assert _slices(grnn.layout()) == {
        "w_ih": (0, 35, -10, 10),
        "w_ho": (35, 45, -10, 10),
        "w_ch": (45, 70, -10, 10),
        "h0": (70, 75, 0, 1),
        "n_hidden": (75, 76, 0, 5),
    }


def test_lrnn_slices():
    assert _slices(lrnn.layout()) == {
        "w_ih": (0, 35, -10, 10),
        "w_ho": (35, 45, -10, 10),
        "w_im": (45, 80, -10, 10),
        "mem_self": (80, 85, 0, 10),  # self-excitation in [0, 10]
        "mem_lateral": (85, 105, -10, 0),  # lateral inhibition in [-10, 0]
        "w_mh": (105, 130, -10, 10),  # memory feeds the hidden layer
        "thresh": (130, 135, 0, 1),
        "m0": (135, 140, 0, 1),
        "connect": (140, 145, 0, 1),
        "n_hidden": (145, 146, 0, 5),
        "n_memory": (146, 147, 0, 5),
    }


def test_structural_genes_ceil_and_uniform():
    lay = lrnn.layout()
    g = np.zeros((5, lay.size))
    g[:, 145] = [0.0, 0.3, 1.0, 4.2, 5.0]
    assert lay.decode_int(g, "n_hidden")[:, 0].tolist() == [1, 1, 1, 5, 5]
    draws = lay.random(np.random.default_rng(0), 20000)
    counts = np.bincount(lay.decode_int(draws, "n_memory")[:, 0], minlength=6)[1:]
    assert counts.min() > 3700 and counts.max() < 4300  # each integer about 1/5


def _lrnn_genome(nh, nm, connect):
    lay = lrnn.layout()
    g = np.random.default_rng(1).uniform(lay.low, lay.high)
    g[lay.slice("n_hidden")] = nh - 0.5
    g[lay.slice("n_memory")] = nm - 0.5
    g[lay.slice("connect")] = connect
    return lay, g


def test_ffnn_mask_and_decode():
    lay = ffnn.layout()
    g = np.random.default_rng(0).uniform(lay.low, lay.high)
    g[45] = 1.5  # two hidden units
    mask = lay.active_mask(g)[0]
    w_ih = mask[:35].reshape(7, 5)
    assert w_ih[:, :2].all() and not w_ih[:, 2:].any()
    w_ho = mask[35:45].reshape(5, 2)
    assert w_ho[:2].all() and not w_ho[2:].any()
    assert mask[45]
    d = ffnn.decode(g, lay)
    assert d["n_hidden"] == 2 and d["w_ih"].shape == (7, 2) and d["w_ho"].shape == (2, 2)
    np.testing.assert_array_equal(d["w_ih"], g[:35].reshape(7, 5)[:, :2])


def test_grnn_mask_and_decode():
    lay = grnn.layout()
    g = np.random.default_rng(0).uniform(lay.low, lay.high)
    g[75] = 3.0
    mask = lay.active_mask(g)[0]
    w_ch = mask[45:70].reshape(5, 5)
    assert w_ch[:3, :3].all() and not w_ch[3:].any() and not w_ch[:, 3:].any()
    assert mask[70:73].all() and not mask[73:75].any()
    d = grnn.decode(g, lay)
    assert d["w_ch"].shape == (3, 3) and d["h0"].shape == (3,)
    np.testing.assert_array_equal(d["w_ch"], g[45:70].reshape(5, 5)[:3, :3])


def test_lrnn_mask_unused_and_unconnected_units():
    connect = [0.9, 0.1, 0.7, 0.9, 0.9]  # unit 1 not interconnected; units 3, 4 unused
    lay, g = _lrnn_genome(nh=2, nm=3, connect=connect)
    mask = lay.active_mask(g)[0]
    seg = {n: mask[lay.slice(n)] for n in lay.names}
    assert seg["w_im"].reshape(7, 5)[:, :3].all() and not seg["w_im"].reshape(7, 5)[:, 3:].any()
    assert seg["mem_self"].tolist() == [True, False, True, False, False]
    pairs = lrnn.lateral_pairs(5)
    expected = [bool(j in (0, 2) and i in (0, 2)) for j, i in pairs]
    assert seg["mem_lateral"].tolist() == expected
    w_mh = seg["w_mh"].reshape(5, 5)
    assert w_mh[:3, :2].all() and not w_mh[3:].any() and not w_mh[:, 2:].any()
    for name in ("thresh", "m0", "connect"):
        assert seg[name].tolist() == [True, True, True, False, False]
    assert seg["n_hidden"].all() and seg["n_memory"].all()


def test_lrnn_decode_memory_matrix():
    lay, g = _lrnn_genome(nh=2, nm=3, connect=[0.9, 0.1, 0.7, 0.0, 0.0])
    g[lay.slice("m0")] = [0.2, 0.5, 0.7, 1.0, 1.0]
    d = lrnn.decode(g, lay)
    assert (d["n_hidden"], d["n_memory"]) == (2, 3)
    assert d["connected"].tolist() == [True, False, True]
    self_w, lat = g[lay.slice("mem_self")], g[lay.slice("mem_lateral")]
    pairs = [tuple(p) for p in lrnn.lateral_pairs(5)]
    w_mm = d["w_mm"]
    assert w_mm[0, 0] == self_w[0] and w_mm[2, 2] == self_w[2] and w_mm[1, 1] == 0.0
    assert w_mm[0, 2] == lat[pairs.index((0, 2))] and w_mm[2, 0] == lat[pairs.index((2, 0))]
    assert w_mm[0, 1] == 0.0 and w_mm[1, 0] == 0.0 and w_mm[1, 2] == 0.0
    assert d["m0"].tolist() == [0.0, 1.0, 1.0]
    assert d["w_mh"].shape == (3, 2) and d["thresh"].shape == (3,)


@pytest.mark.parametrize("name", PACKED_BRAINS)
def test_pack_agrees_with_decode(name):
    mod = BRAINS[name]
    lay = mod.layout(7, 2)
    g = lay.random(np.random.default_rng(2), 30)
    pk = Packing(7, 2, 5, 5)
    packed = mod.pack(g, lay, pk)
    for r in range(30):
        d = mod.decode(g[r], lay)
        u = pk.unpack(packed[r])
        nh, nm = d["n_hidden"], d["n_memory"]
        np.testing.assert_array_equal(u["w_ih"][:, :nh], d["w_ih"])
        assert not u["w_ih"][:, nh:].any() and not u["w_ho"][nh:].any()
        if name == "grnn":
            np.testing.assert_array_equal(u["w_ch"][:nh, :nh], d["w_ch"])
            np.testing.assert_array_equal(u["h0"][:nh], d["h0"])
        if name == "lrnn":
            np.testing.assert_array_equal(u["w_mm"][:nm, :nm], d["w_mm"])
            np.testing.assert_array_equal(u["w_mh"][:nm, :nh], d["w_mh"])
            assert (u["thresh"][nm:] > 1).all()  # absent memory units never fire
            np.testing.assert_array_equal(u["m0"][:nm], d["m0"])


def test_registry_holds_every_brain_and_elman_is_an_alias_of_grnn():
    assert set(BRAINS) == {"ffnn", "grnn", "lrnn", "multinet", "mlp"}
    assert set(PACKED_BRAINS) <= set(BRAINS)
    assert BrainParams(name="elman").name == "grnn"
    assert BrainParams.from_dict({"name": "elman"}).name == "grnn"


@pytest.mark.parametrize("name", ["ffnn", "grnn", "lrnn"])
def test_cached_one_row_masks_are_the_computed_ones(name):
    lay = BRAINS[name].layout(7, 2)
    g = lay.random(np.random.default_rng(5), 300)
    direct = np.asarray(lay.active(lay, g), dtype=bool)
    for row in (*range(300), *range(300)):  # the second pass reads the cache
        np.testing.assert_array_equal(lay.active_mask(g[row : row + 1])[0], direct[row])
    assert 0 < len(lay._masks) < 300  # structures recur


@pytest.mark.parametrize("sizes", [(7, 2, 5, 5), (6, 2, 3, 4), (3, 1, 1, 1)])
def test_lrnn_compiled_pack_is_the_reference_bit_for_bit(sizes):
    """Random genomes and the edge cases (one and all units, every connect pattern of a
    row, structural genes at their bounds): the same bytes, signed zeros included."""
    n_in, n_out, H, M = sizes
    lay = lrnn.layout(n_in, n_out, max_hidden=H, max_memory=M)
    pk = Packing(n_in, n_out, H, M)
    rng = np.random.default_rng(7)
    g = lay.random(rng, 200)
    g[:20] = lay.low  # every weight at its lower bound (negative: the zeroed ones are -0.0)
    g[20:40] = lay.high
    g[40:, lay.slice("connect")] = rng.integers(0, 2, (160, M)) * 0.999
    g[::3, lay.slice("n_hidden")] = 0.0  # ceil 0 -> clipped to 1 unit
    g[1::3, lay.slice("n_memory")] = float(M)
    fast, ref = lrnn.pack(g, lay, pk), lrnn.pack_reference(g, lay, pk)
    assert fast.shape == ref.shape == (200, pk.size)
    assert np.array_equal(fast.view(np.uint64), ref.view(np.uint64))
    assert np.signbit(ref).any() and (fast == 0).any()  # the cases above were there
    assert lrnn.pack(g[:0], lay, pk).shape == (0, pk.size)
    with pytest.raises(ValueError, match="packing"):
        lrnn.pack(g, lay, Packing(n_in, n_out, H + 1, M))

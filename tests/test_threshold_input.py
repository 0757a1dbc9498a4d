"""The memory units' threshold as a bound on the net input (``threshold_input``): the kernels
compare ``net >= bound`` where eq. 3 says ``sigmoid(net) >= thresh``; the two must agree on
every double, which holds when ``fm.sigmoid`` is non-decreasing and the bound is the least
input that reaches the threshold."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from evobrains.brains import Packing, lrnn
from evobrains.brains._common import block_step, threshold_input
from evobrains.kernels import fastmath as fm


def _sig(x: np.ndarray) -> np.ndarray:
    return np.array([fm.sigmoid(float(v)) for v in np.ravel(x)])


@given(st.floats(0.0, 1.0, allow_subnormal=True))
@settings(max_examples=300, deadline=None)
def test_bound_is_the_least_input_that_reaches_the_threshold(t):
    b = float(threshold_input(np.array([t]))[0])
    if b == -np.inf:
        assert fm.sigmoid(-800.0) >= t  # every input fires
        return
    assert np.isfinite(b)
    assert fm.sigmoid(b) >= t
    assert fm.sigmoid(float(np.nextafter(b, -np.inf))) < t


def _bisected(t: float) -> float:
    """The bound by plain bisection over every double in [-800, 800] (the readable
    reference of the compiled bracket-then-bisect)."""
    if fm.sigmoid(-800.0) >= t:
        return -np.inf
    if fm.sigmoid(800.0) < t:
        return np.inf
    key = lambda x: int(np.float64(x).view(np.int64))  # noqa: E731
    lo, hi = -key(800.0), key(800.0)  # negative doubles: -(bits & 0x7FF...)

    def value(k: int) -> float:
        return float(np.int64(k).view(np.float64)) if k >= 0 else -float(
            np.int64(-k).view(np.float64))  # fmt: skip

    while hi > lo + 1:
        mid = (lo + hi) // 2
        if fm.sigmoid(value(mid)) >= t:
            hi = mid
        else:
            lo = mid
    return value(hi)


def test_bound_is_the_plain_bisections_on_every_kind_of_threshold():
    rng = np.random.default_rng(3)
    t = np.concatenate([
        rng.uniform(0, 1, 300),
        _sig(rng.normal(0, 8, 200)),  # values the sigmoid takes exactly
        [0.0, 5e-324, 1e-310, 1e-300, 1e-30, 0.5, 1 - 1e-16, 1 - 2**-53, 1.0, 1.5, 2.0],
    ])  # fmt: skip
    got = threshold_input(t)
    want = np.array([_bisected(float(v)) for v in t])
    np.testing.assert_array_equal(got, want)


def test_bound_edges():
    b = threshold_input(np.array([0.0, 1.0, 2.0, 0.5]))
    assert b[0] == -np.inf  # thresh 0: the certificate's bias units, always on
    assert np.isfinite(b[1]) and fm.sigmoid(b[1]) == 1.0  # thresh 1: only saturated sums
    assert b[2] == np.inf  # 2.0: a padded (absent) unit never fires
    assert fm.sigmoid(b[3]) >= 0.5 > fm.sigmoid(float(np.nextafter(b[3], -np.inf)))
    assert threshold_input(np.zeros((2, 3))).shape == (2, 3)


def test_sigmoid_is_non_decreasing_on_sampled_runs_of_consecutive_doubles():
    # the equivalence rests on it: dense sorted samples over the whole input range, and
    # runs of 200 consecutive doubles around points where rounding could misbehave
    rng = np.random.default_rng(0)
    xs = np.sort(np.concatenate([rng.uniform(-800, 800, 20_000), rng.normal(0, 5, 20_000)]))
    assert np.all(np.diff(_sig(xs)) >= 0)
    centres = np.concatenate([
        rng.normal(0, 4, 40),
        np.log(2.0) * (np.arange(-60, 61) + 0.5),  # where fm.exp's reduction changes k
        threshold_input(rng.uniform(0, 1, 40)),
    ])  # fmt: skip
    for c in centres:
        run = c + np.arange(-100, 100) * np.spacing(abs(c) + 1e-300)
        run = np.sort(run)
        assert np.all(np.diff(_sig(run)) >= 0), c


def _one_unit_step(net_input: float, thresh: float) -> float:
    """The memory unit of a one-input, one-memory LRNN after one block_step whose input is
    ``net_input`` (weight 1, so the sum is the input exactly)."""
    pk = Packing(1, 1, 1, 1)
    row = pk.pack({"w_im": np.ones((1, 1, 1)), "thresh": np.array([[thresh]])}, 1)
    W = np.ascontiguousarray(row.T)
    x = np.array([[net_input]])
    h, m, y = np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1))
    block_step(W, pk.offsets, (1, 1, 1, 1), False, True, x, h, m, y, np.zeros((3, 1)))
    return float(m[0, 0])


@pytest.mark.parametrize("thresh", [0.0, 1e-12, 0.25, 0.5, 0.7, 0.9999, 1.0])
def test_the_step_fires_exactly_where_the_sigmoid_reaches_the_threshold(thresh):
    b = float(threshold_input(np.array([thresh]))[0])
    probes = [-30.0, 0.0, 30.0, 40.0]
    if np.isfinite(b):
        probes += [b, float(np.nextafter(b, -np.inf)), float(np.nextafter(b, np.inf))]
    for a in probes:
        want = 1.0 if fm.sigmoid(a) >= thresh else 0.0
        assert _one_unit_step(a, thresh) == want, (thresh, a)


def test_pack_derives_the_bound_and_refuses_one_given():
    lay = lrnn.layout(7, 2)
    g = lay.random(np.random.default_rng(1), 20)
    pk = Packing(7, 2, 5, 5)
    u = [pk.unpack(r) for r in lrnn.pack(g, lay, pk)]
    for row in u:
        np.testing.assert_array_equal(row["thresh_input"], threshold_input(row["thresh"]))
    with pytest.raises(ValueError, match="thresh_input"):
        pk.pack({"thresh_input": np.zeros((1, 5))}, 1)

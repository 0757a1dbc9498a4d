import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from evobrains.evolution import (
    arith_xover,
    boundary_mutation,
    heuristic_xover,
    multi_nonunif_mutation,
    nonunif_delta,
    nonunif_mutation,
    norm_geom_probabilities,
    norm_geom_select,
    simple_xover,
    unif_mutation,
)

LOW = np.array([0.0, -1.0, 0.0])
HIGH = np.array([10.0, 1.0, 5.0])
X = np.array([2.0, 0.5, 1.0])
Y = np.array([4.0, -0.5, 3.0])


def test_arith_xover_hand(scripted):
    a, b = arith_xover(X, Y, scripted([0.25]))
    np.testing.assert_allclose(a, [3.5, -0.25, 2.5])  # 0.25 X + 0.75 Y
    np.testing.assert_allclose(b, [2.5, 0.25, 1.5])


def test_heuristic_xover_extrapolates_from_the_better(scripted):
    # Y is fitter: child = Y + r (Y - X) = [4,-0.5,3] + 0.5*[2,-1,2] = [5,-1,4]
    a, b = heuristic_xover(X, Y, 1.0, 2.0, LOW, HIGH, scripted([0.5]))
    np.testing.assert_allclose(a, [5.0, -1.0, 4.0])
    np.testing.assert_array_equal(b, Y)


def test_heuristic_xover_tie_counts_second_as_better(scripted):
    a, b = heuristic_xover(X, Y, 1.0, 1.0, LOW, HIGH, scripted([0.0]))
    np.testing.assert_array_equal(a, Y)  # r = 0 -> the better parent itself
    np.testing.assert_array_equal(b, Y)


def test_heuristic_xover_retries_then_gives_the_worse(scripted):
    # from X better: X + r (X - Y) = [2 - 2r, 0.5 + r, 1 - 2r]; gene 2 < 0 for r > 0.5
    a, b = heuristic_xover(X, Y, 3.0, 1.0, LOW, HIGH, scripted([0.9, 0.8, 0.7]), retries=3)
    np.testing.assert_array_equal(a, Y)
    np.testing.assert_array_equal(b, X)
    a, _ = heuristic_xover(X, Y, 3.0, 1.0, LOW, HIGH, scripted([0.9, 0.25]), retries=3)
    np.testing.assert_allclose(a, [1.5, 0.75, 0.5])


def test_simple_xover_hand(scripted):
    a, b = simple_xover(X, Y, scripted(integers=[1]))
    np.testing.assert_array_equal(a, [2.0, -0.5, 3.0])
    np.testing.assert_array_equal(b, [4.0, 0.5, 1.0])


def test_simple_xover_one_gene_is_a_copy(scripted):
    a, b = simple_xover(X[:1], Y[:1], scripted())
    np.testing.assert_array_equal(a, X[:1])
    np.testing.assert_array_equal(b, Y[:1])


def test_unif_and_boundary_mutation_hand(scripted):
    m = unif_mutation(X, LOW, HIGH, scripted([0.75], integers=[2]))
    np.testing.assert_array_equal(m, [2.0, 0.5, 3.75])
    m = boundary_mutation(X, LOW, HIGH, scripted([0.4], integers=[1]))
    np.testing.assert_array_equal(m, [2.0, -1.0, 1.0])
    m = boundary_mutation(X, LOW, HIGH, scripted([0.6], integers=[0]))
    np.testing.assert_array_equal(m, [10.0, 0.5, 1.0])


def test_mask_restricts_the_gene(scripted):
    mask = np.array([False, False, True])
    m = unif_mutation(X, LOW, HIGH, scripted([0.0], integers=[0]), mask=mask)
    np.testing.assert_array_equal(m, [2.0, 0.5, 0.0])  # index 0 of the masked genes = gene 2


def test_nonunif_delta_is_gaots_formula():
    # y * (u (1 - G/Gmax))^b
    assert nonunif_delta(8.0, 0.5, 50, 100, 3) == pytest.approx(8.0 * 0.25**3)
    assert nonunif_delta(8.0, 0.5, 150, 100, 3) == pytest.approx(8.0 * (0.5 * 0.01) ** 3)


def test_nonunif_mutation_hand(scripted):
    # gene 0, up (0.2 < 0.5), u = 0.5, G/Gmax = 0.5: 2 + 8 * (0.25)^3
    m = nonunif_mutation(X, LOW, HIGH, 50, 100, scripted([0.2, 0.5], integers=[0]))
    assert m[0] == pytest.approx(2.0 + 8.0 * 0.25**3)
    # down: 2 - 2 * 0.25^3
    m = nonunif_mutation(X, LOW, HIGH, 50, 100, scripted([0.7, 0.5], integers=[0]))
    assert m[0] == pytest.approx(2.0 - 2.0 * 0.25**3)


def test_multi_nonunif_touches_every_masked_gene(scripted):
    rng = scripted([0.1, 0.9, 0.1, 0.5, 0.5, 0.5])
    m = multi_nonunif_mutation(X, LOW, HIGH, 0, 100, rng, b=1.0, mask=np.array([True, True, False]))
    np.testing.assert_allclose(m, [2 + 8 * 0.5, 0.5 - 1.5 * 0.5, 1.0])


bounds = st.lists(st.tuples(st.floats(-100, 100), st.floats(0.001, 100)), min_size=1, max_size=8)


@settings(max_examples=150, deadline=None)
@given(bounds, st.integers(0, 2**32 - 1), st.integers(1, 120))
def test_no_operator_leaves_the_bounds(b, seed, gen):
    low = np.array([lo for lo, _ in b])
    high = low + np.array([w for _, w in b])
    rng = np.random.default_rng(seed)
    x = low + rng.random(low.size) * (high - low)
    y = low + rng.random(low.size) * (high - low)
    children = [
        *arith_xover(x, y, rng),
        *heuristic_xover(x, y, rng.random(), rng.random(), low, high, rng),
        *simple_xover(x, y, rng),
        unif_mutation(x, low, high, rng),
        boundary_mutation(x, low, high, rng),
        nonunif_mutation(x, low, high, gen, 100, rng),
        multi_nonunif_mutation(x, low, high, gen, 100, rng),
    ]
    for c in children:
        assert np.all(c >= low) and np.all(c <= high)


def test_norm_geom_probabilities_formula_and_ties():
    f = np.array([1.0, 5.0, 3.0, 3.0])
    p = norm_geom_probabilities(f, 0.1)
    qp = 0.1 / (1 - 0.9**4)
    # ranks: 5.0 -> 1; the two 3.0s: the earlier index is worse (rank 3), the later rank 2
    np.testing.assert_allclose(p, [qp * 0.9**3, qp, qp * 0.9**2, qp * 0.9])
    assert p.sum() == pytest.approx(1.0)


def test_norm_geom_select_frequencies_chi_square():
    n, q = 20, 0.08
    f = np.random.default_rng(5).random(n)
    p = norm_geom_probabilities(f, q)
    draws = norm_geom_select(f, q, np.random.default_rng(12345), n=200_000)
    counts = np.bincount(draws, minlength=n)
    chi = stats.chisquare(counts, p * draws.size)
    assert chi.pvalue > 0.001
    # and it is sensitive: the wrong q is rejected
    wrong = norm_geom_probabilities(f, 0.12)
    assert stats.chisquare(counts, wrong * draws.size).pvalue < 1e-6

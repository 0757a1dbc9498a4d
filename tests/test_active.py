import doctest

import numpy as np
import pytest

import evobrains.active.generate as generate_mod
from evobrains.active import (
    CRITICAL,
    METHODS,
    VARIANTS,
    ActiveParams,
    evolve_candidates,
    example_errors,
    generate_candidates,
    novelty,
    one_point_crossover,
    redraw_mutation,
    run_method,
    select_critical,
    select_random,
    step_mutation,
    uncertainty,
    uniform_crossover,
)
from evobrains.active.analysis import (
    distinct_levels,
    examples_to_reach,
    first_arrival_map,
    jump_summary,
    nearest_previous,
    xy_coverage,
)
from evobrains.active.generate import ravel
from evobrains.params import ConfigError
from evobrains.worlds.arm import Arm

SHAPE = (10, 10, 10)


# -- example creation --------------------------------------------------------------------------
def test_crossover_cuts_only_at_coordinate_boundaries():
    rng = np.random.default_rng(0)
    a = np.zeros((200, 3), dtype=np.int64)
    b = np.full((200, 3), 9, dtype=np.int64)
    kids = one_point_crossover(a, b, rng)
    patterns = {tuple(k) for k in (kids == 9).astype(int)}
    assert patterns == {(0, 1, 1), (0, 0, 1)}  # a's prefix, b's suffix, cut at 1 or 2
    uni = uniform_crossover(a, b, rng)
    assert np.all((uni == 0) | (uni == 9)) and len({tuple(k) for k in uni}) == 8


def test_step_mutation_moves_one_coordinate_by_one_cell_inside_the_grid():
    rng = np.random.default_rng(1)
    pts = rng.integers(0, 10, size=(500, 3))
    pts[:50] = 0
    pts[50:100] = 9
    moved = step_mutation(pts, SHAPE, rng)
    diff = np.abs(moved - pts)
    assert np.all(diff.sum(axis=1) == 1)
    assert moved.min() >= 0 and moved.max() <= 9
    rows = np.zeros(500, dtype=bool)
    rows[:10] = True
    part = step_mutation(pts, SHAPE, rng, rows=rows)
    assert np.array_equal(part[10:], pts[10:]) and np.all(np.abs(part[:10] - pts[:10]).sum(1) == 1)


def test_candidates_are_new_distinct_and_on_the_grid():
    rng = np.random.default_rng(2)
    parents = rng.integers(0, 10, size=(30, 3))
    exclude = rng.integers(0, 10, size=(40, 3))
    cand = generate_candidates(parents, shape=SHAPE, n=50, rng=rng, exclude=exclude)
    ids = ravel(cand, SHAPE)
    assert cand.shape == (50, 3) and cand.dtype == np.int64
    assert len(np.unique(ids)) == 50
    assert not np.isin(ids, ravel(parents, SHAPE)).any()
    assert not np.isin(ids, ravel(exclude, SHAPE)).any()
    assert cand.min() >= 0 and cand.max() <= 9


def test_candidates_from_one_parent_start_next_to_it():
    cand = generate_candidates(
        np.array([[0, 0, 0]]), shape=SHAPE, n=3, rng=np.random.default_rng(0), mutation_rate=1.0
    )
    # Only the 3 face neighbours of a corner are one mutation away.
    assert sorted(map(tuple, cand)) == [(0, 0, 1), (0, 1, 0), (1, 0, 0)]


def test_candidates_are_deterministic_given_the_generator_and_fill_up():
    p = np.array([[3, 3, 3], [4, 4, 4]])
    a = generate_candidates(p, shape=SHAPE, n=20, rng=np.random.default_rng(7))
    b = generate_candidates(p, shape=SHAPE, n=20, rng=np.random.default_rng(7))
    c = generate_candidates(p, shape=SHAPE, n=20, rng=np.random.default_rng(8))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert len(a) == 20  # the walk finds new points even from two parents
    # A nearly full grid: only one point is left, and it is found.
    full = np.array([[i, j] for i in range(3) for j in range(3) if (i, j) != (2, 2)])
    last = generate_candidates(full, shape=(3, 3), n=5, rng=np.random.default_rng(0))
    assert last.tolist() == [[2, 2]]


def test_parent_weights_steer_the_search():
    parents = np.array([[0, 0, 0], [9, 9, 9]])
    cand = generate_candidates(
        parents,
        shape=SHAPE,
        n=10,
        rng=np.random.default_rng(3),
        crossover_rate=0.0,
        mutation_rate=1.0,
        parent_weights=np.array([0.0, 1.0]),
    )
    assert np.all(cand.min(axis=1) >= 7)  # all bred from (9, 9, 9)
    with pytest.raises(ValueError, match="parent_weights"):
        generate_candidates(
            parents,
            shape=SHAPE,
            n=2,
            rng=np.random.default_rng(0),
            parent_weights=np.array([-1.0, 1.0]),
        )
    with pytest.raises(ValueError, match="parents: got shape"):
        generate_candidates(np.zeros((0, 3), int), shape=SHAPE, n=2, rng=np.random.default_rng(0))


# -- selection, around any model with predict --------------------------------------------------
class FakeEstimator:
    """Duck-typed like a fitted scikit-learn regressor: only ``predict``, 1-D output."""

    def __init__(self, coef):
        self.coef = np.asarray(coef, dtype=float)

    def predict(self, X):
        return np.asarray(X) @ self.coef


def test_select_critical_works_around_a_fake_estimator():
    rng = np.random.default_rng(4)
    labelled = rng.integers(0, 10, size=(5, 2))
    cand = generate_candidates(labelled, shape=(10, 10), n=12, rng=rng)
    X = cand / 9.0
    y = X[:, 0] ** 2 + X[:, 1]  # the teacher
    est = FakeEstimator([1.0, 1.0])
    pick = select_critical(est, X, y, k=3)
    err = (est.predict(X) - y) ** 2
    assert np.array_equal(np.sort(err[pick]), np.sort(err)[-3:])
    assert err[pick[0]] == err.max()
    assert np.allclose(example_errors(est, X, y), err)
    assert len(select_critical(est, X, y, k=100)) == 12


def test_selection_kinds_and_random():
    class Const:
        def predict(self, X):
            return np.full((len(X), 3), 0.6)

    Y = np.array([[1, 1, 1], [0, 0, 0], [1, 0, 1]], dtype=float)
    assert example_errors(Const(), np.zeros((3, 1)), Y, kind="bits").tolist() == [0, 3, 1]
    assert select_critical(Const(), np.zeros((3, 1)), Y, 1, kind="bits").tolist() == [1]
    r = select_random(10, 4, np.random.default_rng(0))
    assert len(set(r.tolist())) == 4 and r.max() < 10
    with pytest.raises(ValueError, match="kind"):
        example_errors(Const(), np.zeros((3, 1)), Y, kind="abs")


def test_generate_docstring_example_runs():
    res = doctest.testmod(generate_mod, verbose=False)
    assert res.attempted > 0 and res.failed == 0


# -- the loop's bookkeeping --------------------------------------------------------------------
@pytest.fixture(scope="module")
def small_runs():
    p = ActiveParams(budget=23, batch=4, max_epochs=20, candidates=10, given=3)
    arm = Arm()
    return p, {m: run_method(m, 11, arm=arm, params=p) for m in METHODS}


def test_loop_counts_examples_and_queries(small_runs):
    p, runs = small_runs
    for m, r in runs.items():
        ids = r.example_ids()
        assert len(ids) == p.budget, m
        assert len(np.unique(ids)) == len(ids), m  # no duplicates
        asked = set(r.query_order)
        assert set(ids.tolist()) <= asked and r.queries == len(asked), m
        n = [x["examples"] for x in r.rounds]
        assert n[0] == 1 and n[-1] == p.budget and np.all(np.diff(n) > 0), m
        q = [x["queries"] for x in r.rounds]
        assert np.all(np.diff(q) >= 0) and np.all(np.array(q) >= np.array(n)), m
    assert runs["passive"].queries == runs["generate"].queries == p.budget
    assert runs["active"].queries > p.budget  # every GA candidate was labelled
    assert runs["pool"].queries == 1000


def test_loop_takes_given_examples_first_and_shares_them(small_runs):
    p, runs = small_runs
    first = {m: r.example_ids()[: p.given].tolist() for m, r in runs.items()}
    assert len({tuple(v) for v in first.values()}) == 1
    for m, r in runs.items():
        src = [e["source"] for e in r.examples]
        assert src[: p.given] == ["given"] * p.given and "given" not in src[p.given :], m
        assert (r.examples[0]["ix"], r.examples[0]["iy"], r.examples[0]["iz"]) == (0, 0, 0)
    # Same initial network for every method: identical first round.
    r0 = {m: r.rounds[0]["hand_error_mm"] for m, r in runs.items()}
    assert len(set(r0.values())) == 1


def test_loop_acceptance_and_epoch_cap(small_runs):
    p, runs = small_runs
    for r in runs.values():
        for x in r.rounds:
            assert bool(x["accepted"]) == (x["train_max_error"] < p.tolerance)
            assert x["round_epochs"] <= p.max_epochs
            assert x["accepted"] or x["round_epochs"] == p.max_epochs
    assert runs["active"].rounds[0]["accepted"] == 1  # one example is learnt at once


def test_loop_is_deterministic_and_checks_its_input():
    p = ActiveParams(budget=12, batch=3, max_epochs=10)
    a = run_method("active", 3, params=p)
    b = run_method("active", 3, params=p)
    assert a.example_ids().tolist() == b.example_ids().tolist()
    assert a.rounds == b.rounds
    with pytest.raises(ValueError, match="method: got 'smart'"):
        run_method("smart", 0, params=p)
    with pytest.raises(ConfigError, match="given: got 5; allowed: at most budget"):
        ActiveParams(budget=4, given=5)
    with pytest.raises(ValueError, match=r"grid indices: got \(0, 0, 12\)"):
        run_method("passive", 0, params=ActiveParams(budget=3, start=(0, 0, 12)))


# -- measures ----------------------------------------------------------------------------------
def test_analysis_measures_by_hand():
    cells = np.array([[0, 0, 0], [0, 1, 0], [0, 1, 5], [5, 5, 5], [0, 0, 1]])
    amap = first_arrival_map(cells, 10)
    assert amap[0, 0] == 0 and amap[0, 1] == 1 and amap[5, 5] == 3 and (amap >= 0).sum() == 3
    assert xy_coverage(cells, 10) == 0.03 and xy_coverage(cells, 10, n=2) == 0.02
    eu, ch = nearest_previous(cells)
    assert ch.tolist() == [0, 1, 5, 5, 1]
    assert np.allclose(eu, [0, 1, 5, np.sqrt(25 + 16), 1])
    js = jump_summary(cells, first=2, jump_cells=2)
    assert js["jumps"] == 2 and js["first_jump_at"] == 2 and js["jumps_after_first"] == 1
    assert np.isclose(js["start_distance_first"], (1 + np.sqrt(26)) / 2)
    n = np.arange(1, 6)
    assert examples_to_reach(n, np.array([5, 4, 3, 2, 1.0]), 3.0, never=99) == 3
    assert examples_to_reach(n, np.array([5, 4, 3, 2, 1.0]), 0.5, never=99) == 99
    assert distinct_levels(np.array([[1, 2], [1, 3], [1, 3]])) == 1.5


# -- other readings of the GA and of "critical" (named options) --------------------------------
def test_step_mutation_with_larger_steps_stays_on_the_grid_and_reaches_farther():
    rng = np.random.default_rng(5)
    pts = rng.integers(0, 10, size=(4000, 3))
    moved = step_mutation(pts, SHAPE, rng, max_step=4)
    diff = np.abs(moved - pts)
    assert np.all((diff > 0).sum(axis=1) == 1)  # still one coordinate, and it always moves
    assert moved.min() >= 0 and moved.max() <= 9
    assert diff.max() == 4 and set(np.unique(diff.sum(axis=1)).tolist()) == {1, 2, 3, 4}
    # Reflection by hand: from 0 a step of -3 lands on 3; from 9 a step of +2 on 7.
    one = np.array([[0, 5, 5]])
    got = {
        tuple(step_mutation(one, SHAPE, np.random.default_rng(s), max_step=3)[0]) for s in range(60)
    }
    assert all(abs(a - 0) + abs(b - 5) + abs(c - 5) <= 3 for a, b, c in got)
    assert (3, 5, 5) in got and all(a >= 0 for a, _, _ in got)
    with pytest.raises(ValueError, match="max_step"):
        step_mutation(one, SHAPE, rng, max_step=0)


def test_redraw_mutation_moves_one_coordinate_anywhere_on_its_axis():
    rng = np.random.default_rng(3)
    pts = rng.integers(0, 10, size=(5000, 3))
    moved = redraw_mutation(pts, SHAPE, rng)
    diff = np.abs(moved - pts)
    assert np.all((diff > 0).sum(axis=1) == 1)  # one coordinate, and it always moves
    assert moved.min() >= 0 and moved.max() <= 9
    # From 0 every other cell of the axis is reached, about equally often.
    hit = moved[(pts[:, 0] == 0) & (diff[:, 0] > 0), 0]
    assert set(hit.tolist()) == set(range(1, 10))
    rows = np.zeros(len(pts), dtype=bool)
    assert np.array_equal(redraw_mutation(pts, SHAPE, rng, rows=rows), pts)
    flat = redraw_mutation(np.zeros((5, 2), dtype=np.int64), (1, 4), np.random.default_rng(0))
    assert flat[:, 0].max() == 0  # an axis of one cell cannot move
    cand = generate_candidates(
        np.array([[0, 0, 0]]), shape=SHAPE, n=30, rng=np.random.default_rng(1), mutation="redraw"
    )
    assert np.abs(cand).max() > 3  # one redraw reaches far from the single parent
    with pytest.raises(ValueError, match="mutation"):
        generate_candidates(np.array([[0, 0, 0]]), shape=SHAPE, n=3, rng=rng, mutation="hop")


def test_loop_mutation_and_error_kind_options():
    p = ActiveParams(budget=16, batch=4, max_epochs=10, candidates=8)
    far = run_method("active", 2, params=p.replace(mutation="redraw"))
    near = run_method("active", 2, params=p)
    cells = lambda r: np.array([[e["ix"], e["iy"], e["iz"]] for e in r.examples])  # noqa: E731
    d = lambda r: np.abs(cells(r)[1:] - cells(r)[0]).sum(axis=1).mean()  # noqa: E731
    assert d(far) > d(near)
    for kind in ("bits", "angle"):
        r = run_method("active", 2, params=p.replace(error_kind=kind, parent_selection="error"))
        assert len(np.unique(r.example_ids())) == p.budget and r.queries > p.budget
    with pytest.raises(ConfigError, match="error_kind"):
        ActiveParams(error_kind="cubic")


def test_step_mutation_default_keeps_its_random_stream():
    pts = np.random.default_rng(0).integers(0, 10, size=(50, 3))
    a = step_mutation(pts, SHAPE, np.random.default_rng(9))
    b = step_mutation(pts, SHAPE, np.random.default_rng(9), max_step=1)
    assert np.array_equal(a, b)


def test_uncertainty_and_novelty_by_hand():
    class Fixed:
        def predict(self, X):
            return np.array([[0.5, 0.5], [0.0, 1.0], [0.75, 0.0]])

    assert uncertainty(Fixed(), np.zeros((3, 1))).tolist() == [1.0, 0.0, 0.25]
    ref = np.array([[0, 0], [3, 4]])
    assert np.allclose(novelty(np.array([[0, 0], [3, 0], [6, 8]]), ref), [0, 3, 5])
    assert np.all(np.isinf(novelty(np.array([[1, 1]]), np.empty((0, 2)))))


def test_evolve_one_generation_is_generate_candidates_sorted_by_fitness():
    parents = np.array([[2, 2, 2], [5, 5, 5]])
    fit = lambda P: P.sum(axis=1).astype(float)  # noqa: E731
    one = generate_candidates(parents, shape=SHAPE, n=12, rng=np.random.default_rng(4))
    pts, f = evolve_candidates(
        parents, fit, shape=SHAPE, n=12, generations=1, rng=np.random.default_rng(4)
    )
    assert sorted(map(tuple, pts)) == sorted(map(tuple, one))
    assert np.all(np.diff(f) <= 0) and np.array_equal(f, fit(pts))


def test_evolve_climbs_its_fitness_and_asks_about_each_child_once():
    scored = []

    def fit(P):
        scored.extend(ravel(P, SHAPE).tolist())
        return P.sum(axis=1).astype(float)  # maximal at (9, 9, 9)

    parents = np.array([[0, 0, 0], [1, 0, 0]])
    best = []
    for g in (1, 3, 10):
        scored.clear()
        pts, f = evolve_candidates(
            parents, fit, shape=SHAPE, n=6, generations=g, rng=np.random.default_rng(1)
        )
        best.append(f.max())
        assert len(scored) == len(set(scored))  # no child scored twice
        assert not np.isin(ravel(pts, SHAPE), ravel(parents, SHAPE)).any()
        assert len(pts) == 6 and set(ravel(pts, SHAPE).tolist()) <= set(scored)
    assert best[0] < best[1] < best[2] and best[2] >= 9  # one generation reaches <= 4
    with pytest.raises(ValueError, match="generations"):
        evolve_candidates(
            parents, fit, shape=SHAPE, n=3, generations=0, rng=np.random.default_rng()
        )


def test_variants_are_active_with_options_and_teacher_free_ones_ask_only_for_examples():
    p = ActiveParams(budget=16, batch=4, max_epochs=10, candidates=8)
    for name, (base, changes) in VARIANTS.items():
        r = run_method(name, 2, params=p)
        same = run_method(base, 2, params=p.replace(**changes))
        assert r.method == name and r.example_ids().tolist() == same.example_ids().tolist()
    for crit, needs_teacher in CRITICAL.items():
        r = run_method("active", 2, params=p.replace(critical=crit, generations=2))
        assert len(np.unique(r.example_ids())) == p.budget, crit
        if needs_teacher:
            assert r.queries > p.budget, crit
        else:
            assert r.queries == p.budget and set(r.query_order) == set(r.example_ids()), crit
    # Workspace novelty over generations leaves the start's neighbourhood at once.
    far = run_method("active", 2, params=p.replace(critical="novelty", generations=4))
    near = run_method("active", 2, params=p)
    cells = lambda r: np.array([[e["ix"], e["iy"], e["iz"]] for e in r.examples])  # noqa: E731
    assert xy_coverage(cells(far), 10) > xy_coverage(cells(near), 10)
    with pytest.raises(ConfigError, match="critical"):
        ActiveParams(critical="loud")

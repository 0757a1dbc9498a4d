import hashlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from evobrains import seeding
from evobrains.evolution import GaotGA, GaotParams, SteadyStateEA, SteadyStateParams
from evobrains.genome import GenomeLayout, Segment


def sphere(g):
    return -np.sum((g - 0.3) ** 2, axis=1)


def layout(n=12, active=None):
    return GenomeLayout((Segment("x", (n,), -1.0, 1.0),), active=active)


def drive(ga, fn=sphere):
    """Run to the end; returns (per-generation asked row counts, all asks)."""
    asks, per_gen, count = [], [], 0
    while not ga.done:
        req = ga.ask()
        asks.append(req)
        count += len(req.ids)
        if ga.tell(fn(req.genomes) if len(req.ids) else np.zeros(0)) is not None:
            per_gen.append(count)
            count = 0
    return per_gen, asks


def test_table1_counts_bound_the_rows_evaluated():
    ga = GaotGA(layout(20), GaotParams(), population=100, generations=40, rng=seeding.generator(3))
    per_gen, _ = drive(ga)
    assert per_gen[0] == 100  # the initial population
    cycles = per_gen[1:]
    assert len(cycles) == 39  # GAOT: maxGen = 40 runs 39 cycles
    # arith 4 + heuristic 2 (its second child is a parent) + simple 4 + mutations 18 = 28
    assert max(cycles) <= 28
    assert np.mean(cycles) > 20


def test_lazy_evaluation_only_unevaluated_rows_keep_old_fitness():
    """Rows not asked for in a generation are copies of rows whose fitness is known, and
    carry exactly that fitness (a copy made by selection is never re-evaluated)."""
    ga = GaotGA(layout(), GaotParams(), population=60, generations=15, rng=seeding.generator(1))
    known: dict[bytes, float] = {}
    asked_now: set[int] = set()
    while not ga.done:
        req = ga.ask()
        f = sphere(req.genomes) if len(req.ids) else np.zeros(0)
        for g, v in zip(req.genomes, f):
            known[g.tobytes()] = v
        asked_now |= {int(i) for i in req.ids}
        if ga.tell(f) is not None:
            for g, v in zip(ga.pop, ga.fitness):
                assert known[g.tobytes()] == v
            assert len(asked_now) < 60 or ga.generation == 1
            asked_now = set()


def test_arith_children_are_seeded_as_their_own_batch_and_asked_with_the_rest():
    ga = GaotGA(layout(), GaotParams(), population=50, generations=3, rng=seeding.generator(2))
    _, asks = drive(ga)
    assert [(a.generation, a.phase, len(a.ids)) for a in asks][0] == (1, 0, 50)
    later = asks[1:]
    assert [a.generation for a in later] == [2, 3]  # one batch a cycle: no heuristic read
    for req in later:
        assert req.phase == 1
        keys = req.seed_keys
        assert keys.shape == (len(req.ids), 2)
        deferred = keys[:, 0] == 0  # the arithmetic children: seeded as phase 0, GAOT's order
        assert 1 <= deferred.sum() <= 4
        assert np.all(keys[~deferred, 0] == 1) and np.array_equal(keys[:, 1], req.ids)
        np.testing.assert_array_equal(
            req.episode_seeds(9, 2)[deferred],
            seeding.episode_seeds(9, req.generation, req.ids[deferred], 2, phase=0),
        )


def _seeded_run(params, population, generations, seed):
    """A GAOT run whose fitness reads the runner's episode seeds: every value depends on the
    batch (phase) and row a child is seeded as."""
    ga = GaotGA(layout(6), params, population=population, generations=generations,
                rng=seeding.generator(seed))  # fmt: skip
    while not ga.done:
        req = ga.ask()
        s = req.episode_seeds(seed, 1)[:, 0]
        ga.tell(sphere(req.genomes) + (s % np.uint64(10007)).astype(float) * 1e-4)
    return hashlib.sha256(ga.pop.tobytes() + ga.fitness.tobytes()).hexdigest()[:16]


# multi-non-uniform mutation off: numpy's power on arrays may go through SVML on AVX-512
# machines, whose last bit can differ from libm's; every other step is exact everywhere
_NO_MULTI = (0, 3.0)


@pytest.mark.parametrize(
    ("params", "population", "generations", "seed", "expected"),
    [
        (GaotParams(multi_nonunif_mutation=_NO_MULTI), 40, 30, 3, "75f05a51cb8afae9"),
        (GaotParams(heuristic_xover=(6, 3), arith_xover=3, simple_xover=3,
                    multi_nonunif_mutation=_NO_MULTI), 8, 40, 5, "c089e1661b3bc063"),
        (GaotParams(heuristic_xover=(4, 3), reevaluate=True, multi_nonunif_mutation=_NO_MULTI),
         10, 10, 2, "65e3c1af71d2b105"),
    ],
)  # fmt: skip
def test_deferred_arith_children_change_no_value(params, population, generations, seed,
                                                 expected):  # fmt: skip
    """Populations and fitness of commit 1d1abb8, which evaluated the arithmetic children in
    a batch of their own before the heuristic crossover (phase 0) every cycle. The small
    populations make heuristic calls read deferred children often."""
    assert _seeded_run(params, population, generations, seed) == expected


def test_elitism_keeps_the_best():
    ga = GaotGA(layout(), GaotParams(), population=40, generations=30, rng=seeding.generator(4))
    best = -np.inf
    while not ga.done:
        req = ga.ask()
        if ga.tell(sphere(req.genomes) if len(req.ids) else np.zeros(0)) is not None:
            assert ga.fitness.max() >= best
            best = ga.fitness.max()


def test_without_elitism_the_best_can_be_lost():
    lost = False
    for seed in range(5):
        ga = GaotGA(
            layout(),
            GaotParams(elitism=False, selection_q=0.01),
            population=20,
            generations=30,
            rng=seeding.generator(seed),
        )
        best = -np.inf
        while not ga.done:
            req = ga.ask()
            if ga.tell(sphere(req.genomes) if len(req.ids) else np.zeros(0)) is not None:
                lost |= ga.fitness.max() < best
                best = max(best, ga.fitness.max())
    assert lost  # the test of elitism above can fail


def test_functional_mask_protects_unused_genes():
    def active(lay, g):
        m = np.zeros(g.shape, dtype=bool)
        m[:, :6] = True
        return m

    params = GaotParams(arith_xover=0, heuristic_xover=(0, 3), simple_xover=0)
    ga = GaotGA(layout(12, active), params, population=30, generations=20, rng=seeding.generator(5))
    req = ga.ask()
    initial = req.genomes.copy()
    ga.tell(sphere(req.genomes))
    drive(ga)
    # rows only ever get mutated (no crossover), and only in genes 0..5
    tails = {tuple(r[6:]) for r in initial}
    for row in ga.pop:
        assert tuple(row[6:]) in tails
    off = GaotGA(
        layout(12, active),
        params.replace(functional_mutation=False),
        population=30,
        generations=20,
        rng=seeding.generator(5),
    )
    req = off.ask()
    tails = {tuple(r[6:]) for r in req.genomes}
    off.tell(sphere(req.genomes))
    drive(off)
    assert any(tuple(row[6:]) not in tails for row in off.pop)


def test_reevaluate_asks_every_row_and_the_elite():
    ga = GaotGA(
        layout(),
        GaotParams(reevaluate=True),
        population=30,
        generations=4,
        rng=seeding.generator(6),
    )
    _, asks = drive(ga)
    final = [a for a in asks if a.phase == 1]
    assert all(len(a.ids) == 31 for a in final)


def test_state_roundtrip_continues_identically():
    def make():
        return GaotGA(
            layout(), GaotParams(), population=30, generations=25, rng=seeding.generator(7)
        )

    a = make()
    drive(a)
    b = make()
    while b.generation < 9 or b._pending is not None or not b.started:
        req = b.ask()
        b.tell(sphere(req.genomes) if len(req.ids) else np.zeros(0))
    arrays, meta = b.state()
    c = GaotGA.from_state(layout(), GaotParams(), arrays, meta, population=30, generations=25)
    drive(c)
    np.testing.assert_array_equal(a.pop, c.pop)
    np.testing.assert_array_equal(a.fitness, c.fitness)
    assert a.evaluations == c.evaluations


def test_gaot_finds_the_demo_maximum():
    def demo(g):
        x = g[:, 0]
        return x + 10 * np.sin(5 * x) + 7 * np.cos(4 * x)

    lay = GenomeLayout((Segment("x", (1,), 0.0, 9.0),))
    ga = GaotGA(lay, GaotParams(), population=80, generations=25, rng=seeding.generator(1))
    drive(ga, demo)
    x, f = ga.best()
    assert x[0] == pytest.approx(7.8567, abs=1e-3)
    assert f == pytest.approx(24.8554, abs=1e-3)


def test_steady_state_replaces_the_worst_five_percent():
    ea = SteadyStateEA(
        layout(), SteadyStateParams(), population=40, generations=30, rng=seeding.generator(8)
    )
    req = ea.ask()
    ea.tell(sphere(req.genomes))
    start_mean = ea.fitness.mean()
    while not ea.done:
        before = ea.fitness.copy()
        req = ea.ask()
        assert len(req.ids) == 2  # 5 % of 40
        f = sphere(req.genomes)
        ea.tell(f)
        worst = np.sort(before)[:2]
        kept = np.sort(before)[2:]
        # the survivors are exactly the previous rows minus the two worst
        assert sorted(ea.fitness.tolist()) == sorted(kept.tolist() + f.tolist())
        assert worst.max() <= kept.min()
    assert ea.fitness.mean() > start_mean
    assert ea.generation == 30


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1e12, 1e12, allow_nan=False), min_size=1, max_size=700))
def test_population_stats_are_numpys_mean_and_std_bit_for_bit(values):
    from evobrains.evolution.base import population_stats

    f = np.array(values)
    s = population_stats(3, 7, f)
    assert (s.generation, s.evaluations) == (3, 7)
    assert (s.best, s.mean, s.std) == (float(f.max()), float(f.mean()), float(f.std()))

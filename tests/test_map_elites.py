"""MAP-Elites: cells, insertion, re-evaluated means, exact resume, and it illuminates."""

import numpy as np
import pytest

from evobrains.evolution.map_elites import MapElites, MapElitesParams
from evobrains.genome import GenomeLayout, Segment

LAY = GenomeLayout((Segment("x", (2,), -1.0, 1.0),))


def _algo(**kw) -> MapElites:
    params = MapElitesParams(**{"bins": 4, "initial": 8, **kw})
    return MapElites(LAY, params, population=10, generations=5, rng=np.random.default_rng(0))


def test_cells_by_hand():
    a = _algo()
    d = np.array([[0.0, 0.0], [0.26, 0.0], [0.0, 0.26], [1.0, 1.0], [np.nan, 0.6], [2.0, -1.0]])
    assert a.archive.cell_of(d).tolist() == [0, 4, 1, 15, 2, 12]


def test_fittest_per_cell_whatever_the_order():
    a = _algo(initial=4)
    req = a.ask()
    desc = np.array([[0.1, 0.1], [0.1, 0.1], [0.9, 0.9], [0.1, 0.1]])
    a.tell(np.array([1.0, 3.0, 2.0, 2.5]), desc)
    e = a.elites()
    assert e["cell"].tolist() == [0, 15]
    assert e["fitness"].tolist() == [3.0, 2.0]
    assert np.array_equal(e["genomes"][0], req.genomes[1])
    # a later, worse child does not displace the elite; a better one does
    req = a.ask()
    n = req.genomes.shape[0]
    f = np.full(n, 0.5)
    d = np.tile([0.1, 0.1], (n, 1))
    f[0] = 4.0
    a.tell(f, d)
    assert a.archive.fitness[0] == 4.0 and np.array_equal(a.archive.genomes[0], req.genomes[0])


def test_reevaluation_averages_into_the_elite():
    a = _algo(initial=1, reevaluate=0.5)
    a.ask()
    a.tell(np.array([10.0]), np.array([[0.5, 0.5]]))
    req = a.ask()
    assert req.genomes.shape[0] == 10  # 5 children + the one elite re-scored (capped at 1)
    n = req.genomes.shape[0]
    f = np.zeros(n)
    f[-1] = 4.0  # the re-score
    a.tell(f, np.tile([0.0, 0.0], (n, 1)))  # children land elsewhere
    c = a.archive.cell_of(np.array([[0.5, 0.5]]))[0]
    assert a.archive.fitness[c] == pytest.approx(7.0) and a.archive.counts[c] == 2


def test_children_stay_in_the_box():
    a = _algo(iso_sigma=5.0, line_sigma=5.0)
    a.ask()
    a.tell(np.arange(8.0), np.random.default_rng(1).random((8, 2)))
    g = a.ask().genomes
    assert np.all(g >= -1.0) and np.all(g <= 1.0)


def _objective(g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return -np.sum(g**2, axis=1), (g + 1.0) / 2.0


def test_resume_is_bit_identical():
    def run(stop: int | None) -> MapElites:
        a = _algo(initial=20)
        while not a.done:
            if stop is not None and a.generation == stop and a._pending is None and a.started:
                arrays, meta = a.state()
                a = MapElites.from_state(LAY, a.params, arrays, meta, population=10,
                                         generations=5)  # fmt: skip
                stop = None
            req = a.ask()
            a.tell(*_objective(req.genomes))
        return a

    full, resumed = run(None), run(2)
    for k in ("genomes", "fitness", "counts"):
        assert np.array_equal(getattr(full.archive, k), getattr(resumed.archive, k))


def test_fills_the_map():
    params = MapElitesParams(bins=5, initial=20, iso_sigma=0.05, line_sigma=0.2)
    a = MapElites(LAY, params, population=50, generations=40, rng=np.random.default_rng(3))
    first = None
    while not a.done:
        req = a.ask()
        a.tell(*_objective(req.genomes))
        first = a.archive.filled.size if first is None else first
    assert a.archive.filled.size == 25 > first
    assert a.best()[1] > -0.01


def test_tell_needs_descriptors():
    a = _algo()
    a.ask()
    with pytest.raises(ValueError, match="descriptors"):
        a.tell(np.zeros(8))


def test_cma_me_resumes_bit_identically_and_climbs():
    from evobrains.evolution.cma_me import CmaMe, CmaMeParams

    lay = GenomeLayout((Segment("x", (6,), -1.0, 1.0),))
    params = CmaMeParams(bins=5, initial=20, emitters=2, sigma0=0.2, reevaluate=0.0)

    def objective(g):
        return -np.sum((g - 0.3) ** 2, axis=1), (g[:, :2] + 1.0) / 2.0

    def run(stop):
        a = CmaMe(lay, params, population=20, generations=60, rng=np.random.default_rng(5))
        while not a.done:
            if stop is not None and a.started and a.generation == stop:
                arrays, meta = a.state()
                a = CmaMe.from_state(lay, params, arrays, meta, population=20, generations=60)
                stop = None
            req = a.ask()
            a.tell(*objective(req.genomes))
        return a

    full, resumed = run(None), run(17)
    for k in ("genomes", "fitness", "counts"):
        assert np.array_equal(getattr(full.archive, k), getattr(resumed.archive, k))
    assert np.array_equal(full.cov, resumed.cov) and np.array_equal(full.sigma, resumed.sigma)
    start = objective(lay.random(np.random.default_rng(0), 20))[0].max()
    assert full.best()[1] > max(start, -0.1)  # the emitters climb toward the optimum
    assert full.archive.filled.size >= 20


def test_sparse_steps_touch_a_share_of_the_genes():
    lay = GenomeLayout((Segment("x", (200,), -1.0, 1.0),))
    params = MapElitesParams(bins=2, initial=1, iso_sigma=0.1, line_sigma=0.0, gene_rate=0.05)
    a = MapElites(lay, params, population=50, generations=1, rng=np.random.default_rng(2))
    req = a.ask()
    a.tell(np.zeros(1), np.zeros((1, 2)))
    kids = a.ask().genomes[:45]  # 45 children of the one elite, then 5 re-scores of it
    changed = (kids != req.genomes[0]).mean()
    assert 0.03 < changed < 0.07


def test_zero_rate_removes_a_share_of_the_touched_genes():
    lay = GenomeLayout((Segment("x", (400,), -1.0, 1.0), Segment("t", (100,), 0.5, 1.0)))
    base = dict(bins=2, initial=1, iso_sigma=0.1, line_sigma=0.0, gene_rate=0.1)

    def children(**kw):
        a = MapElites(lay, MapElitesParams(**base, **kw), population=50, generations=1,
                      rng=np.random.default_rng(3))  # fmt: skip
        g0 = a.ask().genomes[0]
        a.tell(np.zeros(1), np.zeros((1, 2)))
        return g0, a.ask().genomes[:45]

    g0, kids = children(zero_rate=0.5)
    touched = kids != g0
    x, t = kids[:, :400], kids[:, 400:]
    zeroed = (x == 0.0).mean()  # half of the 10 % touched: about 5 % of the genes
    assert 0.035 < zeroed < 0.065
    assert 0.07 < touched[:, :400].mean() < 0.13  # zeroing is a kind of touch, no extra
    assert np.all(t >= 0.5) and np.any(t == 0.5)  # 0 clipped into a box without 0
    _, plain = children()
    _, off = children(zero_rate=0.0)
    assert np.array_equal(plain, off) and not np.any(plain[:, :400] == 0.0)


def test_a_lucky_child_waits_for_its_confirming_scores():
    a = _algo(initial=1, reevaluate=0.0, confirm=2)
    assert a.confirm_capacity == 2  # 10 rows: at most 2 children x 2 confirmations
    a.ask()
    a.tell(np.array([5.0]), np.array([[0.1, 0.1]]))
    req = a.ask()
    n = req.genomes.shape[0]
    assert n == 10
    f = np.zeros(n)
    f[3] = 9.0  # lucky once: would beat the elite of cell 0
    a.tell(f, np.tile([0.1, 0.1], (n, 1)))
    assert a.archive.fitness[0] == 5.0 and int(a.queue_size) == 1  # not in yet
    req = a.ask()
    assert req.genomes.shape[0] == 10
    assert np.array_equal(req.genomes[-2:], np.repeat(a.queue_genomes[:1], 2, axis=0))
    f = np.zeros(10)
    f[-2:] = [3.0, 3.0]  # its mean over three scores is 5.0: not better than the elite's 5.0
    a.tell(f, np.tile([0.1, 0.1], (10, 1)))
    assert a.archive.fitness[0] == 5.0 and a.archive.counts[0] == 1
    # confirmed: a child whose three scores average above the elite enters, counted thrice
    req = a.ask()
    f = np.zeros(10)
    f[0] = 8.0
    a.tell(f, np.tile([0.1, 0.1], (10, 1)))
    req = a.ask()
    f = np.zeros(10)
    f[-2:] = [7.0, 6.0]
    a.tell(f, np.tile([0.1, 0.1], (10, 1)))
    assert a.archive.fitness[0] == pytest.approx(7.0) and a.archive.counts[0] == 3
    assert np.array_equal(a.archive.genomes[0], req.genomes[-1])


def test_confirmation_resumes_bit_identically_with_a_queue():
    def run(stop: int | None) -> MapElites:
        a = _algo(initial=20, confirm=2, reevaluate=0.2)
        queued = 0
        while not a.done:
            if stop is not None and a.generation == stop and a._pending is None and a.started:
                queued = int(a.queue_size)
                arrays, meta = a.state()
                a = MapElites.from_state(LAY, a.params, arrays, meta, population=10,
                                         generations=5)  # fmt: skip
                stop = None
            req = a.ask()
            f, d = _objective(req.genomes)
            a.tell(f + np.random.default_rng(a.generation).normal(0, 0.1, f.shape), d)
        a.queued_at_stop = queued
        return a

    full, resumed = run(None), run(2)
    assert resumed.queued_at_stop > 0  # the checkpoint held children waiting
    for k in ("genomes", "fitness", "counts", "descriptors"):
        assert np.array_equal(getattr(full.archive, k), getattr(resumed.archive, k))


# -- restarts: independent searches in one run ------------------------------------------------
def _restarting(cls=MapElites, **kw):
    if cls is MapElites:
        params = MapElitesParams(**{"bins": 4, "initial": 8, "restarts": 3, **kw})
    else:
        from evobrains.evolution.cma_me import CmaMeParams

        params = CmaMeParams(bins=4, initial=8, emitters=2, sigma0=0.2, restarts=3, **kw)
    return cls(LAY, params, population=10, generations=6, rng=np.random.default_rng(0))


def test_restarts_split_the_generations_and_start_fresh_archives():
    a = _restarting()
    sizes, fresh_at = [], []
    while not a.done:
        before = int(a.searches_done)
        req = a.ask()
        sizes.append(req.genomes.shape[0])
        if int(a.searches_done) > before:  # this request starts a new search
            fresh_at.append(req.generation)
            kept = a.pool_fitness[before].copy()
        a.tell(*_objective(req.genomes))
        if fresh_at and req.generation == fresh_at[-1]:
            # the new archive holds only the random start; the old one is in the pool
            assert a.archive.filled.size <= 8
            assert np.isfinite(kept).sum() >= 1
    # generations 0..6: search 0 is 0-2, search 1 starts at 3 (2 = 6 // 3), search 2 at 5
    assert fresh_at == [3, 5]
    assert sizes == [8, 10, 10, 8, 10, 8, 10]
    assert a.evaluations == 3 * 8 + 4 * 10 and int(a.searches_done) == 2


def test_restart_candidates_and_best_span_every_search():
    a = _restarting()
    while not a.done:
        req = a.ask()
        a.tell(*_objective(req.genomes))
    cands = a.candidates(2)
    assert cands.shape == (6, 2)  # the 2 fittest of each of the 3 archives
    fits = [a.pool_fitness[0], a.pool_fitness[1], a.archive.fitness]
    for k, f in enumerate(fits):
        top = np.sort(f[np.isfinite(f)])[::-1][:2]
        got = _objective(cands[2 * k : 2 * k + 2])[0]
        # each search's candidates are its own two fittest elites, fittest first (an
        # elite's stored fitness is its score: no re-scores with reevaluate's noise-free
        # objective change it)
        assert np.allclose(got, top)
    assert a.best()[1] == max(float(f[np.isfinite(f)].max()) for f in fits)


@pytest.mark.parametrize("cls", ["map_elites", "cma_me"])
def test_restarts_resume_bit_identically_across_a_restart(cls):
    from evobrains.evolution.cma_me import CmaMe

    klass = MapElites if cls == "map_elites" else CmaMe

    def run(stop):
        a = _restarting(klass)
        while not a.done:
            if stop is not None and a.started and a.generation == stop:
                arrays, meta = a.state()
                a = klass.from_state(LAY, a.params, arrays, meta, population=10, generations=6)
                stop = None
            req = a.ask()
            a.tell(*_objective(req.genomes))
        return a

    full = run(None)
    for stop in (2, 3):  # just before the second search starts, and just after
        resumed = run(stop)
        for k in ("genomes", "fitness", "counts"):
            assert np.array_equal(getattr(full.archive, k), getattr(resumed.archive, k))
            assert np.array_equal(getattr(full, f"pool_{k}"), getattr(resumed, f"pool_{k}"))


def test_restarts_are_checked():
    from evobrains.params import ConfigError

    with pytest.raises(ConfigError, match=r"map_elites.restarts: got 7; allowed: at most"):
        MapElites(LAY, MapElitesParams(restarts=7), population=10, generations=6,
                  rng=np.random.default_rng(0))  # fmt: skip
    a = _algo()  # a checkpoint written without restarts does not load as one with them
    a.tell(*_objective(a.ask().genomes))
    arrays, meta = a.state()
    with pytest.raises(ValueError, match="no pool_genomes"):
        MapElites.from_state(LAY, MapElitesParams(bins=4, initial=8, restarts=2), arrays, meta,
                             population=10, generations=5)  # fmt: skip


def test_one_search_keeps_the_checkpoint_format():
    # restarts = 1 (the default) writes the archive alone, as before restarts existed, so
    # older checkpoints load and resume
    a = _algo(restarts=1)
    a.tell(*_objective(a.ask().genomes))
    arrays, meta = a.state()
    assert set(arrays) == {"genomes", "fitness", "descriptors", "counts"}
    b = MapElites.from_state(LAY, a.params, arrays, meta, population=10, generations=5)
    assert np.array_equal(b.ask().genomes, a.ask().genomes)


def test_focus_breeds_a_share_of_the_children_from_the_rare_cells():
    # an archive whose cells with descriptor 1 >= 0.8 are few: with no mutation, a child is
    # a copy of its parent, so the children show where their parents came from
    params = MapElitesParams(bins=4, initial=16, iso_sigma=0.0, line_sigma=0.0,
                             focus_share=0.5, focus_axis=1, focus_min=0.8)  # fmt: skip
    a = MapElites(LAY, params, population=40, generations=3, rng=np.random.default_rng(2))
    g = a.ask().genomes
    d = np.column_stack([np.linspace(0, 1, 16), np.where(np.arange(16) < 2, 0.9, 0.1)])
    a.tell(np.arange(16.0), d)
    rare = {tuple(a.archive.genomes[c]) for c in a.archive.filled
            if a.archive.descriptors[c, 1] >= 0.8}  # fmt: skip
    assert 1 <= len(rare) <= 2
    kids = a.ask().genomes[: 40 - 4]  # the last rows re-score elites (reevaluate 0.1)
    from_rare = np.array([tuple(k) in rare for k in kids])
    assert from_rare[:18].all()  # round(0.5 * 36) children from the rare cells, first
    assert from_rare[18:].mean() < 0.6  # the rest drawn uniformly from all cells
    assert g.shape == (16, 2)


def test_focus_on_two_axes_breeds_from_the_cells_that_reach_both():
    params = MapElitesParams(bins=4, initial=16, iso_sigma=0.0, line_sigma=0.0, focus_share=0.5,
                             focus_axis=1, focus_min=0.8, focus_second_axis=0,
                             focus_second_min=0.5)  # fmt: skip
    a = MapElites(LAY, params, population=40, generations=3, rng=np.random.default_rng(2))
    a.ask()
    # axis 1 high in four cells (rows 0-3), axis 0 high too only in rows 2-3
    d = np.column_stack([np.r_[0.0, 0.3, 0.6, 0.9, np.linspace(0, 1, 12)],
                         np.where(np.arange(16) < 4, 0.9, 0.1)])  # fmt: skip
    a.tell(np.arange(16.0), d)
    both = {
        tuple(a.archive.genomes[c])
        for c in a.archive.filled
        if a.archive.descriptors[c, 1] >= 0.8 and a.archive.descriptors[c, 0] >= 0.5
    }
    one = {tuple(a.archive.genomes[c]) for c in a.archive.filled
           if a.archive.descriptors[c, 1] >= 0.8} - both  # fmt: skip
    assert len(both) == 2 and len(one) == 2
    kids = [tuple(k) for k in a.ask().genomes[:18]]
    assert all(k in both for k in kids)  # never from the cells that reach one axis only


def test_focus_is_checked_and_off_by_default():
    from evobrains.params import ConfigError

    with pytest.raises(ConfigError, match="focus_axis: got 2"):
        MapElitesParams(descriptors=2, focus_share=0.5, focus_axis=2)
    with pytest.raises(ConfigError, match="focus_second_axis: got 1; allowed: -1 or an axis"):
        MapElitesParams(descriptors=2, focus_share=0.5, focus_axis=1, focus_second_axis=1)
    with pytest.raises(ConfigError, match="focus_second_axis: got 2"):
        MapElitesParams(descriptors=2, focus_share=0.5, focus_axis=1, focus_second_axis=2)
    assert MapElitesParams().focus_share == 0.0 and MapElitesParams().focus_second_axis == -1

"""Incremental evolution (``[training] from_generation``): a search's episodes are the test
world's until that generation, its training tables' from it on; at the change an archive
search re-scores its elites in the new world and rebuilds its map from those scores; a run
resumes bit for bit on either side of the change and across it."""

import json
from pathlib import Path

import numpy as np
import pytest

from evobrains.config import load_config
from evobrains.evolution.archive import NOT_ADDED, REMAP_PHASE
from evobrains.evolution.map_elites import MapElites, MapElitesParams
from evobrains.genome import GenomeLayout, Segment
from evobrains.params import ConfigError
from evobrains.runs import RunStopped, resume_run, run_experiment
from evobrains.tasks import build_problem

SMALL = [
    "generations=6",
    "population=30",
    "map_elites.initial=30",
    "evaluation.episodes=1",
    "evaluation.select_top=4",
    "evaluation.select_episodes=2",
    "checkpoint_every=1",
    "checkpoint_min_s=0",
    "world.lifetime=60",
]
STAGED = [*SMALL, "training.swaps=3", "training.from_generation=4"]


def _rows(path):
    lines = (Path(path) / "metrics.csv").read_text().splitlines()
    return [",".join(line.split(",")[:-1]) for line in lines]


def _best(path):
    return json.loads((Path(path) / "best.json").read_text())


def test_training_tables_start_at_their_generation():
    cfg = load_config("foraging-lrnn-changing", ["training.swaps=3", "training.from_generation=4"])
    swaps = [build_problem(cfg.problem_spec(training=True, generation=g)).consts.swaps
             for g in (0, 3, 4, 9, None)]  # fmt: skip
    assert swaps == [0, 0, 3, 3, 3]
    assert build_problem(cfg.problem_spec()).consts.swaps == 0  # the test world never
    assert build_problem(cfg.problem_spec(generation=9)).consts.swaps == 0


def test_episodes_before_the_start_are_the_test_worlds_and_change_after(tmp_path):
    staged = load_config("foraging-lrnn-changing-strong", STAGED, seed=3)
    plain = load_config("foraging-lrnn-changing-strong", SMALL, seed=3)
    run_experiment(staged, tmp_path / "staged", progress="quiet")
    run_experiment(plain, tmp_path / "plain", progress="quiet")
    a, b = _rows(tmp_path / "staged")[1:], _rows(tmp_path / "plain")[1:]
    assert a[:4] == b[:4]  # generations 0-3: the same search in the same world
    assert a[4:] != b[4:]
    # the change re-scored every elite: generation 4 counts those evaluations too
    ev = [int(r.split(",")[1]) for r in a]
    assert ev[:4] == [30, 60, 90, 120]
    assert ev[4] - ev[3] > 30 and ev[5] - ev[4] == 30


def test_a_staged_run_resumes_bit_identically_before_at_and_after_the_change(tmp_path):
    c = load_config("foraging-lrnn-changing-strong", STAGED, seed=5)
    full = run_experiment(c, tmp_path / "full", progress="quiet")
    for stop in (2, 3, 4):
        part = tmp_path / f"part{stop}"
        with pytest.raises(RunStopped):
            run_experiment(c, part, progress="quiet", stop_after=stop)
        resume_run(part, progress="quiet")
        assert _rows(full.run_dir) == _rows(part), stop
        assert _best(full.run_dir) == _best(part), stop


def test_world_changed_rebuilds_the_archive_from_the_new_scores():
    layout = GenomeLayout((Segment("x", (3,), -1.0, 1.0),))
    params = MapElitesParams(bins=4, descriptors=1, initial=4, reevaluate=0.0)
    algo = MapElites(layout, params, population=4, generations=5,
                     rng=np.random.default_rng(0))  # fmt: skip
    req = algo.ask()
    genomes = req.genomes
    algo.tell(np.array([1.0, 2.0, 3.0, 4.0]), np.array([[0.1], [0.3], [0.6], [0.9]]))
    assert algo.archive.filled.size == 4
    before = algo.generation, algo.evaluations
    state = algo.rng.bit_generator.state
    algo.world_changed()
    remap = algo.ask()
    assert remap.phase == REMAP_PHASE and remap.generation == algo.generation + 1
    np.testing.assert_array_equal(remap.genomes, algo.archive.genomes[algo.archive.filled])
    assert algo.rng.bit_generator.state == state  # the re-score draws nothing
    # in the new world rows 0 and 1 share a cell (row 1 fitter), row 2 is worse than before
    assert algo.tell(np.array([5.0, 6.0, -1.0, 0.5]),
                     np.array([[0.8], [0.8], [0.1], [0.4]])) is None  # fmt: skip
    assert (algo.generation, algo.evaluations) == (before[0], before[1] + 4)
    a = algo.archive
    assert sorted(a.filled.tolist()) == [0, 1, 3]
    np.testing.assert_array_equal(a.genomes[3], genomes[1])  # the fitter of the shared cell
    assert a.fitness[3] == 6.0 and a.fitness[0] == -1.0 and a.fitness[1] == 0.5
    assert a.counts[a.filled].tolist() == [1, 1, 1]
    assert (a.fitness[a.filled] > -np.inf).all() and NOT_ADDED == 0
    children = algo.ask()  # then generations go on as before
    assert children.phase == 0 and children.generation == before[0] + 1


def test_rescore_keeps_every_elite_in_its_cell_with_its_new_score():
    layout = GenomeLayout((Segment("x", (3,), -1.0, 1.0),))
    params = MapElitesParams(bins=4, descriptors=1, initial=4, reevaluate=0.0,
                             world_change="rescore")  # fmt: skip
    algo = MapElites(layout, params, population=4, generations=5,
                     rng=np.random.default_rng(0))  # fmt: skip
    algo.ask()
    algo.tell(np.array([1.0, 2.0, 3.0, 4.0]), np.array([[0.1], [0.3], [0.6], [0.9]]))
    a = algo.archive
    genomes, desc = a.genomes.copy(), a.descriptors.copy()
    algo.world_changed()
    remap = algo.ask()
    np.testing.assert_array_equal(remap.genomes, genomes[a.filled])
    # the new descriptors would put rows 0 and 1 in one cell: rescore ignores them
    assert algo.tell(np.array([5.0, 6.0, -1.0, 0.5]),
                     np.array([[0.8], [0.8], [0.1], [0.4]])) is None  # fmt: skip
    assert algo.archive is a and a.filled.tolist() == [0, 1, 2, 3]
    assert a.fitness.tolist() == [5.0, 6.0, -1.0, 0.5] and a.counts.tolist() == [1, 1, 1, 1]
    np.testing.assert_array_equal(a.genomes, genomes)
    np.testing.assert_array_equal(a.descriptors, desc)


def test_keep_leaves_the_archive_and_a_staged_run_only_changes_its_episodes(tmp_path):
    layout = GenomeLayout((Segment("x", (3,), -1.0, 1.0),))
    params = MapElitesParams(bins=4, descriptors=1, initial=4, world_change="keep")
    algo = MapElites(layout, params, population=4, generations=5,
                     rng=np.random.default_rng(0))  # fmt: skip
    algo.ask()
    algo.tell(np.array([1.0, 2.0, 3.0, 4.0]), np.array([[0.1], [0.3], [0.6], [0.9]]))
    fitness = algo.archive.fitness.copy()
    algo.world_changed()
    nxt = algo.ask()
    assert nxt.phase == 0 and nxt.generation == 1  # children, not a re-score
    np.testing.assert_array_equal(algo.archive.fitness, fitness)
    # in a run: the same evaluations each generation, different scores from the change on
    kept = load_config("foraging-lrnn-changing-strong",
                       [*STAGED, 'map_elites.world_change="keep"'], seed=3)  # fmt: skip
    plain = load_config("foraging-lrnn-changing-strong", SMALL, seed=3)
    run_experiment(kept, tmp_path / "kept", progress="quiet")
    run_experiment(plain, tmp_path / "plain", progress="quiet")
    a, b = _rows(tmp_path / "kept")[1:], _rows(tmp_path / "plain")[1:]
    assert a[:4] == b[:4] and a[4:] != b[4:]
    assert [r.split(",")[1] for r in a] == [r.split(",")[1] for r in b]


def test_world_changed_only_between_generations():
    layout = GenomeLayout((Segment("x", (2,), -1.0, 1.0),))
    params = MapElitesParams(bins=2, descriptors=1, initial=2)
    algo = MapElites(layout, params, population=2, generations=3,
                     rng=np.random.default_rng(1))  # fmt: skip
    with pytest.raises(RuntimeError, match="between generations"):
        algo.world_changed()  # nothing told yet
    algo.ask()
    with pytest.raises(RuntimeError, match="between generations"):
        algo.world_changed()  # a request pending


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["training.from_generation=3"], "training.from_generation: got 3; allowed: 0 unless "
         "training.swaps > 0"),
        (["training.swaps=2", "training.from_generation=7"],
         r"training.from_generation: got 7; allowed: 0 to the run's generations \(6\)"),
    ],
)  # fmt: skip
def test_bad_starts_are_refused_with_the_field(overrides, message):
    with pytest.raises(ConfigError, match=message):
        load_config("foraging-lrnn-changing-strong", [*SMALL, *overrides])


def test_an_algorithm_that_cannot_rescore_is_refused(tmp_path):
    late = ["generations=6", "training.swaps=2", "training.from_generation=3"]
    c = load_config("foraging-lrnn-changing", late)
    with pytest.raises(ConfigError, match="training.from_generation: got 3; allowed: 0 with "
                       "algorithm 'gaot'.*map_elites"):  # fmt: skip
        run_experiment(c, tmp_path / "r", progress="quiet")
    assert not (tmp_path / "r").exists()


def test_the_old_archive_stays_a_candidate_pool_and_survives_a_checkpoint():
    layout = GenomeLayout((Segment("x", (3,), -1.0, 1.0),))
    params = MapElitesParams(bins=4, descriptors=1, initial=4, reevaluate=0.0,
                             keep_old_archive=True)  # fmt: skip
    algo = MapElites(layout, params, population=4, generations=5,
                     rng=np.random.default_rng(0))  # fmt: skip
    algo.ask()
    algo.tell(np.array([1.0, 2.0, 3.0, 4.0]), np.array([[0.1], [0.3], [0.6], [0.9]]))
    old = algo.archive.genomes.copy()
    assert algo.candidates(2).shape[0] == 2  # one archive before the change
    algo.world_changed()
    algo.ask()
    algo.tell(np.array([5.0, 6.0, -1.0, 0.5]), np.array([[0.8], [0.8], [0.1], [0.4]]))
    cands = algo.candidates(2)  # the 2 fittest of the old archive, then of the new
    np.testing.assert_array_equal(cands[:2], old[[3, 2]])
    np.testing.assert_array_equal(cands[2:], old[[1, 3]])  # rows 1 (6.0) and 3 (0.5)
    algo.ask()
    algo.tell(np.zeros(4), np.full((4, 1), 0.05))
    arrays, meta = algo.state()
    back = MapElites.from_state(layout, params, arrays, meta, population=4, generations=5)
    np.testing.assert_array_equal(back.candidates(2), algo.candidates(2))
    with pytest.raises(ConfigError, match="map_elites.keep_old_archive: got true; allowed: "
                       "false with restarts > 1"):  # fmt: skip
        MapElites(layout, MapElitesParams(bins=4, descriptors=1, initial=4, restarts=2,
                                          keep_old_archive=True),
                  population=4, generations=5, rng=np.random.default_rng(0))  # fmt: skip


POOLED = [*STAGED, "map_elites.keep_old_archive=true", 'evaluation.select_world="test"']


def test_selection_in_the_test_world_among_both_archives(tmp_path):
    from evobrains import seeding

    c = load_config("foraging-lrnn-changing-strong", POOLED, seed=4)
    run_experiment(c, tmp_path / "pooled", progress="quiet")
    best = _best(tmp_path / "pooled")
    sel = best["selection"]
    assert sel["world"] == "test" and sel["candidates"] == 8  # 4 from each archive
    # the reported score is the genome's mean on the test world's selection episodes
    test = build_problem(c.problem_spec())
    seeds = seeding.selection_seeds(4, 2)[None]
    g = np.array(best["genome"])[None]
    assert best["fitness"] == float(test.evaluate(g, seeds).mean())
    staged = build_problem(c.problem_spec(training=True))
    assert staged.consts.swaps == 3 and test.consts.swaps == 0
    for stop in (3, 4):  # resumes bit for bit on either side of the change
        part = tmp_path / f"part{stop}"
        with pytest.raises(RunStopped):
            run_experiment(c, part, progress="quiet", stop_after=stop)
        resume_run(part, progress="quiet")
        assert _rows(tmp_path / "pooled") == _rows(part) and _best(part) == best, stop

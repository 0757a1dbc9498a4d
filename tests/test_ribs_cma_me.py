"""CMA-ME of pyribs behind the ask/tell interface (evolution/ribs_cma_me.py): it climbs,
resumes bit for bit from its replayed checkpoint, runs through the run machinery, and the
project's own grid archive judges insertions as pyribs' does."""

import json
import sys

import numpy as np
import pytest

pytest.importorskip("ribs")

from evobrains.config import load_config  # noqa: E402
from evobrains.evolution import RibsCmaMe, RibsCmaMeParams  # noqa: E402
from evobrains.evolution.archive import GridArchive  # noqa: E402
from evobrains.params import ConfigError  # noqa: E402
from evobrains.runs import RunStopped, resume_run, run_experiment  # noqa: E402


class Box:
    """Six genes in [-5, 5]; fitness -|g|^2, descriptors the first two genes squashed."""

    size = 6
    low, high = np.full(6, -5.0), np.full(6, 5.0)

    def random(self, rng, n):
        return rng.uniform(self.low, self.high, (n, self.size))


def score(g):
    return -np.sum(g**2, axis=1), (np.tanh(g[:, :2]) + 1) / 2


def drive(algo):
    asks = []
    while not algo.done:
        req = algo.ask()
        assert np.all((req.genomes >= Box.low) & (req.genomes <= Box.high))
        asks.append(req.genomes.copy())
        algo.tell(*score(req.genomes))
    return asks


def fresh(generations, seed=1):
    params = RibsCmaMeParams(bins=10, initial=50)
    rng = np.random.default_rng(seed)
    return RibsCmaMe(Box(), params, population=36, generations=generations, rng=rng)


def test_it_climbs_and_fills_the_grid():
    algo = fresh(60)
    drive(algo)
    start = np.max(score(Box().random(np.random.default_rng(1), 50))[0])
    best, f = algo.best()
    assert f == pytest.approx(score(best[None])[0][0]) and f > start + 5
    e = algo.elites()
    assert e["cell"].size > 50 and np.all(np.diff(e["cell"]) > 0)
    assert np.array_equal(algo.candidates(3)[0], best)
    assert algo.evaluations == 50 + 60 * 36


def test_it_resumes_bit_for_bit_from_its_checkpoint():
    whole = fresh(30)
    asks = drive(whole)
    part = fresh(12)
    drive(part)
    arrays, meta = part.state()
    assert arrays["told_fitness"].shape == (12, 36) and json.dumps(meta)
    again = RibsCmaMe.from_state(Box(), RibsCmaMeParams(bins=10, initial=50), arrays, meta,
                                 population=36, generations=30)  # fmt: skip
    rest = drive(again)
    assert len(rest) == 18 and all(
        np.array_equal(a, b) for a, b in zip(asks[13:], rest, strict=True)
    )
    a, b = whole.elites(), again.elites()
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert whole.state()[1] == again.state()[1]  # counters and the run's generator too
    other = fresh(30, seed=2)
    drive(other)
    assert not np.array_equal(other.best()[0], whole.best()[0])


def test_a_checkpoint_of_other_settings_is_refused():
    algo = fresh(5)
    drive(algo)
    arrays, meta = algo.state()
    with pytest.raises(ValueError, match="seeds have shape"):
        RibsCmaMe.from_state(Box(), RibsCmaMeParams(bins=10, initial=50, emitters=2), arrays,
                             meta, population=36, generations=5)  # fmt: skip
    with pytest.raises(ValueError, match="told_fitness and told_descriptors have shapes"):
        RibsCmaMe.from_state(Box(), RibsCmaMeParams(bins=10, initial=50), arrays, meta,
                             population=40, generations=5)  # fmt: skip


def test_the_project_grid_archive_judges_as_pyribs_does():
    from ribs.archives import GridArchive as RibsGrid

    rng = np.random.default_rng(7)
    ours = GridArchive(8, 2, 3)
    theirs = RibsGrid(solution_dim=3, dims=[8, 8], ranges=[(0.0, 1.0)] * 2)
    for _ in range(30):
        g = rng.normal(size=(25, 3))
        f = rng.normal(size=25)
        d = rng.uniform(0, 1, (25, 2))
        d[:3] = [0.0, 1.0], [0.999, 0.5], [0.125, 0.125]  # edges and a cell boundary
        status, gain = ours.judge(f, d)
        info = theirs.add(g, f, d)
        ours.insert(g, f, d)
        assert np.array_equal(status, info["status"])
        assert np.allclose(gain, info["value"])
    data = theirs.data(["index", "objective", "solution"])
    order = np.argsort(data["index"])
    assert np.array_equal(ours.filled, data["index"][order])
    assert np.array_equal(ours.fitness[ours.filled], data["objective"][order])
    assert np.array_equal(ours.genomes[ours.filled], data["solution"][order])


SMALL = ["generations=6", "population=40", "ribs_cma_me.initial=40", "evaluation.episodes=1",
         "evaluation.select_top=5", "evaluation.select_episodes=3", "checkpoint_every=2",
         "checkpoint_min_s=0"]  # fmt: skip


def _rows(path):
    return [line.rsplit(",", 1)[0] for line in (path / "metrics.csv").read_text().splitlines()]


def test_a_foraging_run_resumes_bit_identically(tmp_path):
    c = load_config("foraging-lrnn-changing-ribs-cma-me", SMALL, seed=4)
    assert type(c.algorithm) is RibsCmaMeParams
    full = run_experiment(c, tmp_path / "full", progress="quiet")
    with pytest.raises(RunStopped):
        run_experiment(c, tmp_path / "part", progress="quiet", stop_after=3)
    resume_run(tmp_path / "part", progress="quiet")
    assert _rows(full.run_dir) == _rows(tmp_path / "part")
    best = json.loads((full.run_dir / "best.json").read_text())
    assert best == json.loads((tmp_path / "part" / "best.json").read_text())
    assert best["selection"]["candidates"] == 5


@pytest.mark.parametrize(
    "override, message",
    [
        (["population=3"], "population: got 3; allowed: at least ribs_cma_me.emitters"),
        (["ribs_cma_me.ranker='best'"], "ribs_cma_me.ranker: got 'best'"),
        (
            ["training.swaps=3", "training.from_generation=3"],
            "training.from_generation: got 3; allowed: 0 with algorithm 'ribs_cma_me'",
        ),
    ],
)
def test_bad_settings_are_one_clear_error(tmp_path, override, message):
    with pytest.raises(ConfigError, match=message):
        c = load_config("foraging-lrnn-changing-ribs-cma-me", [*SMALL, *override], seed=1)
        run_experiment(c, tmp_path / "x", progress="quiet")
    assert not (tmp_path / "x").exists()  # refused before anything is written


def test_without_pyribs_the_error_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "ribs", None)  # import ribs raises ImportError
    with pytest.raises(ConfigError, match=r'pip install "evobrains\[qd\]"'):
        fresh(3)


def test_the_same_run_with_one_or_two_threads(tmp_path):
    for t in (1, 2):
        c = load_config("foraging-lrnn-changing-ribs-cma-me",
                        [*SMALL, "generations=3", f"evaluation.threads={t}"], seed=2)  # fmt: skip
        run_experiment(c, tmp_path / f"t{t}", progress="quiet")
    assert _rows(tmp_path / "t1") == _rows(tmp_path / "t2")
    best = [json.loads((tmp_path / f"t{t}" / "best.json").read_text()) for t in (1, 2)]
    assert best[0] == best[1]


def test_the_comparison_example_runs_both_on_the_same_settings(tmp_path):
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
    try:
        from ribs_vs_own_cma_me import OWN, PRESET, run_one
    finally:
        sys.path.pop(0)
    rows = [run_one(name, 0, 1, tmp_path) for name in ("ribs_cma_me", "cma_me")]
    assert [r["evaluations"] for r in rows] == [1000 + 144] * 2  # the same budget
    assert all(np.isfinite(r["test_fitness"]) for r in rows)
    assert run_one("cma_me", 0, 1, tmp_path) == rows[1]  # a finished run is read again
    own = load_config(PRESET, OWN, seed=0)
    theirs = load_config(PRESET, [], seed=0)
    for k in ("bins", "initial", "emitters", "sigma0"):
        assert getattr(own.algorithm, k) == getattr(theirs.algorithm, k), k

"""Any optimizer: evaluate_genomes / genome_bounds, lazy exports, the CMA-ES example."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import evobrains
from evobrains import seeding
from evobrains.config import load_config
from evobrains.interop import _extras, problem_for
from evobrains.tasks import build_problem

PRESET = "foraging-lrnn-changing"
ROOT = Path(__file__).resolve().parents[1]


def test_import_evobrains_stays_light():
    code = (
        "import sys, evobrains; heavy = {'numba', 'gymnasium', 'pettingzoo', 'cma', 'matplotlib'};"
        "print(sorted(heavy & set(sys.modules)));"
        "evobrains.evaluate_genomes; evobrains.genome_bounds"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    assert "evaluate_genomes" in dir(evobrains)
    with pytest.raises(AttributeError):
        evobrains.no_such_thing  # noqa: B018


def test_evaluate_genomes_is_a_runs_evaluation():
    config = load_config(PRESET, seed=3)
    problem = build_problem(config.problem_spec())
    low, high = evobrains.genome_bounds(PRESET)
    assert low.shape == high.shape == (problem.layout.size,) and np.all(low < high)
    g = problem.layout.random(np.random.default_rng(0), 12)
    ids = np.arange(100, 112)
    seeds = seeding.episode_seeds(3, 7, ids, 2, phase=1)
    want = problem.evaluate(g, seeds).mean(axis=1)
    got = evobrains.evaluate_genomes(PRESET, g, seed=3, episodes=2, generation=7, ids=ids, phase=1)
    np.testing.assert_array_equal(got, want)
    same = evobrains.evaluate_genomes(config, g[:5], seed=3, episodes=2, generation=7,
                                      ids=ids[:5], phase=1)  # fmt: skip
    np.testing.assert_array_equal(same, want[:5])  # a Config works too; rows independent
    default = evobrains.evaluate_genomes(PRESET, g, seed=3)
    np.testing.assert_array_equal(
        default, problem.evaluate(g, seeding.episode_seeds(3, 0, np.arange(12), 1))[:, 0]
    )
    assert problem_for(PRESET, seed=3) is problem_for(PRESET, seed=3)  # built once
    with pytest.raises(ValueError, match="episodes"):
        evobrains.evaluate_genomes(PRESET, g, seed=3, episodes=0)


def test_missing_extra_names_the_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "cma", None)  # as if not installed
    with pytest.raises(ImportError, match=r"pip install 'evobrains\[interop\]'"):
        _extras.require("cma", "the CMA-ES example")


def test_cma_example_evolves_through_evaluate_genomes(tmp_path):
    pytest.importorskip("cma")
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        from cma_foraging import run_cma
    finally:
        sys.path.pop(0)
    preset = tmp_path / "short.toml"
    preset.write_text('extends = "foraging-lrnn-changing"\n[world]\nlifetime = 20.0\n')
    a = run_cma(str(preset), seed=1, evaluations=100, test_episodes=4, verbose=False)
    b = run_cma(str(preset), seed=1, evaluations=100, test_episodes=4, verbose=False)
    assert a["evaluations"] == 100 and a["generations"] == 6  # 5 x 18 + a cut batch of 10
    low, high = evobrains.genome_bounds(PRESET)
    assert np.all((a["best_genome"] >= low) & (a["best_genome"] <= high))
    assert np.isfinite(a["test_fitness"]) and a["best_fitness"] >= 0
    np.testing.assert_array_equal(a["best_genome"], b["best_genome"])  # seeded: reproducible


def test_out_of_bounds_genomes_are_rejected_or_clipped():
    low, high = evobrains.genome_bounds("foraging-lrnn-changing")
    g = np.vstack([(low + high) / 2, (low + high) / 2])
    g[1, 3] = high[3] + 1.0
    with pytest.raises(ValueError, match=r"row 1 gene 3 .* within the layout's bounds"):
        evobrains.evaluate_genomes("foraging-lrnn-changing", g, seed=0)
    clipped = evobrains.evaluate_genomes("foraging-lrnn-changing", g, seed=0, out_of_bounds="clip")
    inside = g.copy()
    inside[1, 3] = high[3]
    assert np.array_equal(
        clipped, evobrains.evaluate_genomes("foraging-lrnn-changing", inside, seed=0)
    )
    with pytest.raises(ValueError, match="out_of_bounds"):
        evobrains.evaluate_genomes("foraging-lrnn-changing", g, seed=0, out_of_bounds="wrap")


def test_a_ga_driven_by_hand_with_seed_rows_is_the_run(tmp_path):
    """``ids, phase = req.seed_rows()`` give evaluate_genomes a run's own evaluations: the
    arithmetic children GAOT defers keep their batch's seeds (phase 0) in the final batch."""
    from evobrains.evolution import GaotGA
    from evobrains.runs import run_experiment
    from evobrains.runs.checkpoint import load_checkpoint

    config = load_config(PRESET, ["population=30", "generations=10"], seed=4)
    run_experiment(config, tmp_path / "run", progress="quiet")
    arrays, _ = load_checkpoint(tmp_path / "run" / "checkpoint" / "state.npz")
    ga = GaotGA(build_problem(config.problem_spec()).layout, config.algorithm,
                population=30, generations=10,
                rng=seeding.generator(4, seeding.ALGORITHM))  # fmt: skip
    deferred = 0
    while not ga.done:
        req = ga.ask()
        ids, phases = req.seed_rows()
        deferred += int(np.sum(phases[: len(ids)] == 0)) if req.generation > 1 else 0
        ga.tell(evobrains.evaluate_genomes(config, req.genomes, seed=4,
                                           generation=req.generation, ids=ids,
                                           phase=phases))  # fmt: skip
    assert deferred > 0  # arithmetic children were asked with their own batch's seeds
    np.testing.assert_array_equal(ga.pop, arrays["population"])
    np.testing.assert_array_equal(ga.fitness, arrays["fitness"])

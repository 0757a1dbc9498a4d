"""The archives kept in results/ (evobrains archive): finished runs (and unfinished ones with
their checkpoints), every one of them a run its reproduction makes with today's presets, so
that `evobrains resume` on a copy keeps or continues them and `evobrains report` reads them."""

import json
from pathlib import Path

import numpy as np
import pytest

from evobrains.experiments import reproduce as registry
from evobrains.experiments.archive import finished_runs
from evobrains.runs import RunDir
from evobrains.runs.jobs import _existing

RESULTS = Path(__file__).resolve().parents[1] / "results"
ARCHIVES = sorted(p.parent for p in RESULTS.glob("*/arguments.json"))


def _jobs(arc: Path, tmp_path: Path, monkeypatch) -> dict[str, object]:
    """The reproduction's runs, by path relative to its folder, as its driver makes them."""
    args = registry.read_arguments(arc)
    mod = registry.driver(args["paper"])
    driver = __import__(f"{mod.__name__}.driver", fromlist=["driver"])
    jobs: dict[str, object] = {}
    monkeypatch.setattr(driver, "run_jobs", lambda js, **kw: jobs.update(
        {p.relative_to(tmp_path).as_posix(): c for c, p in js}))  # fmt: skip
    monkeypatch.setattr(driver, "build_report", lambda out, **kw: [])
    if hasattr(driver, "choose"):
        monkeypatch.setattr(driver, "choose", lambda *a: None)
    extra = {"variant": args["variant"]} if args.get("variant") else {}
    if args.get("arms") is not None:
        extra["arms"] = tuple(args["arms"])
    driver.reproduce(tmp_path, seeds=args["seeds"], seed_base=args["seed_base"],
                     quick=args["quick"], progress=False, **extra)  # fmt: skip
    return jobs


def test_results_has_an_archive():
    assert ARCHIVES, "results/ holds no archive (a folder with arguments.json)"


@pytest.mark.parametrize("arc", ARCHIVES, ids=lambda p: p.name)
def test_an_archive_holds_finished_runs_of_its_reproduction(arc, tmp_path, monkeypatch):
    done, unfinished = finished_runs(arc)
    assert done or unfinished
    checkpoints = {p.parent.parent for p in arc.rglob("state.npz")}
    assert checkpoints == set(unfinished), "a checkpoint for each unfinished run, no other"
    jobs = _jobs(arc, tmp_path, monkeypatch)
    for run in unfinished:  # archived with --unfinished: resume continues it
        rel = run.relative_to(arc).as_posix()
        assert rel in jobs and _existing(jobs[rel], run) == "partial", rel
    for run in done:
        rel = run.relative_to(arc).as_posix()
        rd = RunDir(run)
        best = rd.best()
        if rel.startswith("runs/") and "portfolio" in best:  # a portfolio's chosen member
            member = best["portfolio"]["chosen"]
            source = f"searches/{member}/{run.name}"
            assert (arc / source / "best.json").is_file(), rel
            assert best["genome"] == RunDir(arc / source).best()["genome"], rel
            continue
        assert rel in jobs, f"{rel}: not a run of the reproduction its arguments.json names"
        assert _existing(jobs[rel], run) == "finished", rel  # resume keeps it as it is
        rows = rd.metrics()
        config = jobs[rel]
        assert rows["generation"][-1] == config.run.generations == best["generation"], rel
        genome = np.array(best["genome"])
        info = json.loads((run / "run.json").read_text())
        assert info["status"] == "finished" and genome.ndim == 1 and np.all(np.isfinite(genome))


@pytest.mark.parametrize("arc", [a for a in ARCHIVES if (a / "tuned.json").is_file()],
                         ids=lambda p: p.name)  # fmt: skip
def test_an_archives_tuned_certificates_are_what_the_report_would_reuse(arc):
    # the report reuses a row whose start and settings match today's: check that they do,
    # that only the free weights moved, and that each genome scores its row's test fitness
    from evobrains.experiments.archive import read_rows
    from evobrains.experiments.capi_doya_2005 import levels, row_cache, tuned
    from evobrains.seeding import held_out_seeds

    rows = tuned.read_tuned(arc)
    assert rows and len({(r["arm"], r["seed"]) for r in rows}) == len(rows)
    lrnn = [{"arm": r["arm"], "seed": r["seed"]} for r in rows if r["arm"].endswith("-lrnn")]
    ceilings = levels.layout_ceilings(lrnn, 20)
    # the layout ceilings the archive keeps are these, key and numbers, where it has them:
    # exactly but for the gains' last bits, which numpy's BLAS kernels make CPU-dependent
    # (docs/guarantees.md, "Another CPU"); the report reuses the kept gains, so the tuned rows'
    # starts are built from those
    kept = {(c["arm"], c["seed"]): c for c in read_rows(arc / "ceilings.json", "ceilings")}
    for c in ceilings:
        k = kept.setdefault((c["arm"], c["seed"]), c)
        assert {**k, "gains": None} == {**c, "gains": None}, (c["arm"], c["seed"])
        assert k["gains"] == pytest.approx(c["gains"], rel=1e-12, abs=1e-12), (c["arm"], c["seed"])
    gains = {key: c["gains"] for key, c in kept.items()}
    for r in rows:
        env, brain = r["arm"].split("-")
        assert (r["iterations"], r["population"], r["sigmas"], r["episodes"]) == (
            tuned.ITERATIONS, tuned.POPULATION, list(tuned.SIGMAS), 20)  # fmt: skip
        pr = levels.env_problem(env, brain, seed=r["seed"])
        start = tuned._starts(brain, pr, gains.get((r["arm"], r["seed"])))[r["start"]]
        assert row_cache.digest(start) == r["start_digest"], (r["arm"], r["seed"])
        g, lay = np.array(r["genome"]), pr.layout
        fixed = np.ones(lay.size, bool)
        for name in tuned.FREE[brain]:
            fixed[lay.slice(name)] = False
        assert np.array_equal(g[fixed], start[fixed]) and np.all((g >= lay.low) & (g <= lay.high))
        f = pr.evaluate(np.repeat(g[None], 20, axis=0), held_out_seeds(r["seed"], 20)[:, None])
        assert float(f.mean()) == pytest.approx(r["fitness"]), (r["arm"], r["seed"])

import pytest

from evobrains.config import load_config
from evobrains.report import build_run_report
from evobrains.report.elite_map import _elites
from evobrains.report.run_report import RUN_FIGURES
from evobrains.runs import RunDir, run_experiment
from evobrains.tasks import TASKS, build_problem

CASES = {
    "foraging": ("foraging-lrnn-changing", ("best_trajectory", "best_activations")),
    "transport": ("transport-paper", ("best_paths", "best_settling")),
}


def test_every_world_task_has_run_figures():
    assert set(RUN_FIGURES) == set(TASKS) - {"function"} == set(CASES)


@pytest.mark.parametrize("task", list(CASES))
def test_run_report_has_the_worlds_figures(tmp_path, task):
    preset, names = CASES[task]
    cfg = load_config(preset, ["population=20", "generations=2"], seed=1)
    d = run_experiment(cfg, tmp_path / "r", progress="quiet").run_dir
    assert not (d / "report.html").exists()  # a run writes numbers; the report is asked for
    build_run_report(d)
    for name in ("fitness", *names):
        assert (d / "figures" / f"{name}.png").stat().st_size > 1000
        assert (d / "figures" / f"{name}.svg").is_file()
    html = (d / "report.html").read_text()
    assert html.count("data:image/png;base64,") == 3


QD = [("foraging-lrnn-changing-strong", "map_elites"),
      ("foraging-lrnn-changing-ribs-cma-me", "ribs_cma_me")]  # fmt: skip


@pytest.mark.parametrize("preset, table", QD)
def test_a_quality_diversity_run_report_maps_its_archive(tmp_path, preset, table):
    if table == "ribs_cma_me":
        pytest.importorskip("ribs")
    small = ["population=24", "generations=3", f"{table}.initial=30", "evaluation.episodes=1",
             "evaluation.select_top=3", "evaluation.select_episodes=2"]  # fmt: skip
    d = run_experiment(load_config(preset, small, seed=1), tmp_path / "r", progress="quiet").run_dir
    build_run_report(d)
    assert (d / "figures" / "archive.png").stat().st_size > 1000
    html = (d / "report.html").read_text()
    cfg = load_config(preset, small, seed=1)
    elites, generation = _elites(RunDir(d), cfg, build_problem(cfg.problem_spec()))
    assert generation == 3 and 0 < elites["cell"].size <= 400
    assert f"{elites['cell'].size} of 400 cells filled" in html
    assert html.count("data:image/png;base64,") == 4  # fitness, archive, trajectory, activations


def test_an_unreadable_checkpoint_leaves_the_map_out_and_says_why(tmp_path):
    small = ["population=24", "generations=2", "map_elites.initial=30", "evaluation.episodes=1"]
    cfg = load_config("foraging-lrnn-changing-strong", small, seed=1)
    d = run_experiment(cfg, tmp_path / "r", progress="quiet").run_dir
    (d / "checkpoint" / "state.npz").write_bytes(b"not a checkpoint")
    build_run_report(d)
    html = (d / "report.html").read_text()
    assert "No archive map: checkpoint" in html and "unreadable" in html
    assert not (d / "figures" / "archive.png").exists()


def test_a_ribs_run_reported_without_pyribs_says_why_it_has_no_map(tmp_path, monkeypatch):
    import sys

    pytest.importorskip("ribs")
    small = ["population=24", "generations=2", "ribs_cma_me.initial=30", "evaluation.episodes=1"]
    cfg = load_config("foraging-lrnn-changing-ribs-cma-me", small, seed=1)
    d = run_experiment(cfg, tmp_path / "r", progress="quiet").run_dir
    monkeypatch.setitem(sys.modules, "ribs", None)  # as on a machine without the qd extra
    build_run_report(d)
    html = (d / "report.html").read_text()
    assert "No archive map: algorithm: got" in html and "evobrains[qd]" in html


def test_an_archived_quality_diversity_run_keeps_its_map_without_its_checkpoint(tmp_path):
    from evobrains.experiments.archive import archive
    from evobrains.report.elite_map import ELITES

    small = ["population=24", "generations=3", "map_elites.initial=30", "evaluation.episodes=1"]
    cfg = load_config("foraging-lrnn-changing-strong", small, seed=2)
    d = run_experiment(cfg, tmp_path / "r", progress="quiet").run_dir
    build_run_report(d)
    live = (d / "report.html").read_text()
    archive(d, tmp_path / "a")
    a = tmp_path / "a"
    assert not (a / "checkpoint").exists() and (a / ELITES).stat().st_size < 20_000
    kept, generation = _elites(RunDir(a), cfg, build_problem(cfg.problem_spec()))
    mine, _ = _elites(RunDir(d), cfg, build_problem(cfg.problem_spec()))
    assert generation == 3 and "genomes" not in kept
    for k in kept:  # the map's arrays, as the checkpoint's archive holds them
        assert (kept[k] == mine[k]).all(), k
    build_run_report(a)
    html = (a / "report.html").read_text()
    caption = f"{kept['cell'].size} of 400 cells filled"
    assert caption in html and caption in live
    archive(a, tmp_path / "b")  # an archive of the archive carries the map
    assert (tmp_path / "b" / ELITES).read_bytes() == (a / ELITES).read_bytes()
    (a / ELITES).unlink()  # archived before maps were kept: archiving again adds it
    assert archive(d, a).kept == [d.name] and (a / ELITES).is_file()
    (a / ELITES).write_bytes(b"not an archive map")
    build_run_report(a)
    html = (a / "report.html").read_text()
    assert "No archive map: checkpoint" in html and "unreadable" in html

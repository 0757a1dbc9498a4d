import pytest

from evobrains.config import load_config
from evobrains.report import build_run_report
from evobrains.report.run_report import RUN_FIGURES
from evobrains.runs import run_experiment
from evobrains.tasks import TASKS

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

from evobrains.config import load_config
from evobrains.runs import run_experiment


def test_foraging_run_report_has_path_and_activations(tmp_path):
    cfg = load_config("foraging-lrnn-changing", ["population=20", "generations=2"], seed=1)
    d = run_experiment(cfg, tmp_path / "r", progress="quiet").run_dir
    for name in ("fitness", "best_trajectory", "best_activations"):
        assert (d / "figures" / f"{name}.png").stat().st_size > 1000
        assert (d / "figures" / f"{name}.svg").is_file()
    html = (d / "report.html").read_text()
    assert html.count("data:image/png;base64,") == 3

import json
import shutil
from pathlib import Path

import pytest

from evobrains.experiments.archive import archive
from evobrains.experiments.claims import read_claims
from evobrains.experiments.reproduce import reproduce
from evobrains.experiments.zhang_arm import driver as zhang_arm
from evobrains.params import ConfigError
from evobrains.runs import RunDir, RunStopped, load_run_config, run_active


def metrics_without_wall(run_dir):
    return [
        line.rsplit(",", 1)[0] for line in (Path(run_dir) / "metrics.csv").read_text().splitlines()
    ]


@pytest.fixture
def tiny(monkeypatch):
    real = zhang_arm.settings

    def small(quick, variant=zhang_arm.DEFAULT_VARIANT):
        cfg = real(quick, variant)
        cfg["active"].update(budget=16, batch=4, max_epochs=15, candidates=8)
        return cfg

    monkeypatch.setattr(zhang_arm, "settings", small)


CLAIMS = [
    "continuous-improvement",
    "fewer-examples",
    "xy-coverage",
    "local-then-jumps",
    "early-angle-variety",
    "learner-fits",
]


def test_reproduce_fair_test_beside_the_settings_as_read(tmp_path, tiny):
    out = tmp_path / "fair"
    claims = reproduce("zhang-arm", out, seeds=2, quick=True, progress=False, workers=2)
    assert [c.id for c in claims] == CLAIMS
    meta = json.loads((out / "reproduce.json").read_text())
    assert meta["variant"] == "fair" and meta["methods"] == list(zhang_arm.methods("fair"))
    ms = meta["method_settings"]
    assert ms["as-read-active"]["mlp"]["hidden"] == 20 and ms["active"]["mlp"]["hidden"] > 20
    assert ms["as-read-active"]["active"]["budget"] == ms["active"]["active"]["budget"] == 16
    assert ms["reach-1"]["active"]["mutation"] == "step"
    assert ms["active"]["active"]["error_kind"] == "angle"
    assert ms["active-squared"]["active"]["error_kind"] == "squared"
    data = json.loads((out / "claims.json").read_text())
    # bit, angle and hand error side by side; the verdict on hand error
    few = data[1]["measured"]
    assert {k for k in few if k.startswith("reach.") and k.endswith(".active")} == {
        f"reach.{m}.active" for m in ("bit_error_rate", "angle_error_deg", "hand_error_mm")
    }
    assert data[1]["rule"].startswith("reach.hand_error_mm.passive > reach.hand_error_mm.active")
    cont = data[0]["measured"]
    assert len(cont["checkpoints"]) == 6 and len(cont["conditions"]) == 5
    assert all(len(cont[f"p_falls.{m}.active"]) == 5 for m in ("bit_error_rate", "hand_error_mm"))
    fit = data[5]["measured"]
    assert len(fit["final.hand_error_mm.passive"]) == 2
    assert "accepted_share_median.as-read-passive" in fit
    assert (out / "figures" / "tradeoff.png").stat().st_size > 1000
    html = (out / "report.html").read_text()
    assert "as-read-active" in html and "Locality against efficiency" in html
    arc = archive(out, tmp_path / "arc")  # arm runs have checkpoints and no map
    assert len(arc.copied) == len(meta["methods"]) * 2 and arc.left_out == []
    assert not list((tmp_path / "arc").rglob("elites.npz"))
    assert not list((tmp_path / "arc").rglob("state.npz"))
    # The same runs one process at a time: the same files.
    again = tmp_path / "serial"
    reproduce("zhang-arm", again, seeds=2, quick=True, progress=False, workers=1)
    for m in meta["methods"]:
        a, b = out / "runs" / f"{m}-seed1", again / "runs" / f"{m}-seed1"
        assert metrics_without_wall(a) == metrics_without_wall(b), m


def test_reproduce_writes_figures_claims_and_report(tmp_path, tiny):
    out = tmp_path / "arm"
    claims = reproduce(
        "zhang-arm", out, seeds=2, quick=True, progress=False, variant="as-read", workers=1
    )
    ids = [c.id for c in claims]
    assert ids == [*CLAIMS, "active-novelty-fewer-examples", "active-config-fewer-examples"]
    data = json.loads((out / "claims.json").read_text())
    assert [d["id"] for d in data] == ids
    assert all({"id", "claim", "measured", "passed"} <= set(d) for d in data)
    for name in ("generalisation", "exploration", "config_space", "locality"):
        for ext in ("png", "svg"):
            assert (out / "figures" / f"{name}.{ext}").stat().st_size > 1000
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64") == 5 and "Claims" in html  # + trade-off
    meta = json.loads((out / "reproduce.json").read_text())
    assert meta["paper"] == "zhang-arm" and meta["seeds"] == [0, 1]
    methods = zhang_arm.methods("as-read")
    for m in methods:
        for s in (0, 1):
            run = out / "runs" / f"{m}-seed{s}"  # an ordinary arm run directory
            assert (run / "metrics.csv").read_text().startswith("round,examples,queries,")
            assert len((run / "examples.csv").read_text().splitlines()) == 17
            assert 'task = "arm"' in (run / "config.toml").read_text()
            assert (run / "checkpoint" / "state.npz").is_file()
    rows = json.loads((out / "results.json").read_text())
    assert {(r["method"], r["seed"]) for r in rows} == {(m, s) for m in methods for s in (0, 1)}
    # errors at the report points past the budget are left out; at the budget, per seed
    few = data[1]["measured"]
    assert not [k for k in few if k.startswith("mean_error_at_")]
    assert len(few["final.hand_error_mm.active"]) == 2
    shown = {k for d in data for k in d["measured"] if k.startswith("mean_queries.")}
    assert shown == {f"mean_queries.{m}" for m in methods}
    nov = data[6]["measured"]
    assert nov["mean_queries.active-novelty"] == 16  # teacher-free: asks only for examples
    assert len(nov["reach.hand_error_mm.active-novelty"]) == 2
    assert "Extra reading" in data[6]["claim"] and "Extra reading" in data[7]["claim"]
    cov = data[2]["measured"]
    assert cov["coverage_examples"] == 16 and len(cov["coverage.active"]) == 2

    # The report rebuilds from the run directories alone, with the same claims; a method run
    # of a reproduction made before run directories (its own run.json) still reads.
    old_style = out / "runs" / "generate-seed0"
    result = json.loads((old_style / "result.json").read_text())
    shutil.rmtree(old_style)
    old_style.mkdir()
    (old_style / "run.json").write_text(json.dumps(result))
    (out / "report.html").unlink()
    assert zhang_arm.build_report(out) == out / "report.html"
    again = read_claims(out / "claims.json")
    assert [(c.id, c.passed) for c in again] == [(c.id, c.passed) for c in claims]
    assert json.loads((out / "claims.json").read_text()) == data

    # A killed reproduction continues: finished method runs are kept, an unfinished one
    # resumes from its checkpoint, to the same result.
    cut = out / "runs" / "pool-seed1"
    metrics = metrics_without_wall(cut)
    config = load_run_config(RunDir(cut))
    shutil.rmtree(cut)
    with pytest.raises(RunStopped):
        run_active(config, cut, progress="quiet", stop_after=1)
    (out / "claims.json").unlink()
    kept = (out / "runs" / "active-seed0" / "result.json").stat().st_mtime_ns
    reproduce("zhang-arm", out, seeds=2, quick=True, progress=False, variant="as-read", workers=1)
    assert (out / "runs" / "active-seed0" / "result.json").stat().st_mtime_ns == kept
    assert metrics_without_wall(cut) == metrics
    assert json.loads((out / "claims.json").read_text()) == data
    # A run directory of another config is never mixed in.
    (cut / "config.toml").write_text(config.with_run(seed=9).to_toml())
    with pytest.raises(ConfigError, match="holds a run of another config"):
        reproduce("zhang-arm", out, seeds=2, quick=True, progress=False, variant="as-read")


def test_reproduce_refuses_other_backends(tmp_path):
    with pytest.raises(ConfigError, match="--backend: got 'ray'"):
        zhang_arm.reproduce(tmp_path, seeds=1, seed_base=0, quick=True, backend="ray")

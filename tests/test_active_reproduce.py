import json

import pytest

from evobrains.experiments.claims import read_claims
from evobrains.experiments.reproduce import reproduce
from evobrains.experiments.zhang_arm import driver as zhang_arm


@pytest.fixture
def tiny(monkeypatch):
    real = zhang_arm.settings

    def small(quick):
        cfg = real(quick)
        cfg["active"].update(budget=16, batch=4, max_epochs=15, candidates=8)
        return cfg

    monkeypatch.setattr(zhang_arm, "settings", small)


def test_reproduce_writes_figures_claims_and_report(tmp_path, tiny):
    out = tmp_path / "arm"
    claims = reproduce("zhang-arm", out, seeds=2, quick=True, progress=False)
    ids = [c.id for c in claims]
    assert ids == [
        "fewer-examples",
        "xy-coverage",
        "local-then-jumps",
        "early-angle-variety",
        "active-novelty-fewer-examples",
        "active-config-fewer-examples",
    ]
    data = json.loads((out / "claims.json").read_text())
    assert [d["id"] for d in data] == ids
    assert all({"id", "claim", "measured", "passed"} <= set(d) for d in data)
    for name in ("generalisation", "exploration", "config_space", "locality"):
        for ext in ("png", "svg"):
            assert (out / "figures" / f"{name}.{ext}").stat().st_size > 1000
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64") == 4 and "Claims" in html
    meta = json.loads((out / "reproduce.json").read_text())
    assert meta["paper"] == "zhang-arm" and meta["seeds"] == [0, 1]
    for m in zhang_arm.RUN_METHODS:
        for s in (0, 1):
            run = out / "runs" / f"{m}-seed{s}"
            assert (run / "rounds.csv").read_text().startswith("round,examples,queries,")
            assert len((run / "examples.csv").read_text().splitlines()) == 17
    rows = json.loads((out / "results.json").read_text())
    assert {(r["method"], r["seed"]) for r in rows} == {
        (m, s) for m in zhang_arm.RUN_METHODS for s in (0, 1)
    }
    assert set(data[0]["measured"]["mean_error_at"]) == {"16"}
    assert set(data[0]["measured"]["mean_queries"]) == set(zhang_arm.RUN_METHODS)
    nov = data[4]["measured"]
    assert nov["mean_queries"]["active-novelty"] == 16  # teacher-free: asks only for examples
    assert len(nov["examples_to_reach"]["active-novelty"]) == 2
    assert "Extra reading" in data[4]["claim"] and "Extra reading" in data[5]["claim"]
    cov = data[1]["measured"]
    assert cov["examples"] == 16 and len(cov["active_training_coverage"]) == 2

    # The report rebuilds from the saved runs alone, with the same claims.
    (out / "report.html").unlink()
    assert zhang_arm.build_report(out) == out / "report.html"
    again = read_claims(out / "claims.json")
    assert [(c.id, c.passed) for c in again] == [(c.id, c.passed) for c in claims]

    # A killed reproduction continues: finished method runs are kept, an unfinished one (no
    # run.json: it is written last) is done again from its start, to the same result.
    cut = out / "runs" / "pool-seed1"
    rounds = (cut / "rounds.csv").read_text()
    (cut / "run.json").unlink()
    (out / "claims.json").unlink()
    kept = (out / "runs" / "active-seed0" / "run.json").stat().st_mtime_ns
    reproduce("zhang-arm", out, seeds=2, quick=True, progress=False)  # the same: continued
    assert (out / "runs" / "active-seed0" / "run.json").stat().st_mtime_ns == kept
    assert (cut / "rounds.csv").read_text() == rounds
    assert json.loads((out / "claims.json").read_text()) == data


def test_reproduce_refuses_other_backends(tmp_path):
    from evobrains.params import ConfigError

    with pytest.raises(ConfigError, match="--backend: got 'ray'"):
        zhang_arm.reproduce(tmp_path, seeds=1, seed_base=0, quick=True, backend="ray")

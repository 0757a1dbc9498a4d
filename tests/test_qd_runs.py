"""Quality-diversity runs through the run machinery: descriptors reach the algorithm, the
reported genome is chosen on held-out selection episodes, and runs resume bit for bit."""

import json
from pathlib import Path

import pytest

from evobrains.config import load_config
from evobrains.runs import RunStopped, resume_run, run_experiment

SMALL = [
    "generations=6",
    "population=40",
    "map_elites.initial=40",
    "evaluation.episodes=1",
    "evaluation.select_top=5",
    "evaluation.select_episodes=3",
    "checkpoint_every=2",
    "checkpoint_min_s=0",
]


def _rows(path):
    lines = (Path(path) / "metrics.csv").read_text().splitlines()
    return [",".join(line.split(",")[:-1]) for line in lines]


def _best(path):
    return json.loads((Path(path) / "best.json").read_text())


def test_strong_search_resumes_bit_identically(tmp_path):
    c = load_config("foraging-lrnn-changing-strong", SMALL, seed=4)
    full = run_experiment(c, tmp_path / "full", progress="quiet")
    with pytest.raises(RunStopped):
        run_experiment(c, tmp_path / "part", progress="quiet", stop_after=3)
    resume_run(tmp_path / "part", progress="quiet")
    assert _rows(full.run_dir) == _rows(tmp_path / "part")
    assert _best(full.run_dir) == _best(tmp_path / "part")
    b = _best(full.run_dir)
    sel = b["selection"]
    assert sel["candidates"] == 5 and len(sel["scores"]) == 5
    assert b["fitness"] == max(sel["scores"]) == sel["scores"][sel["rank"]]
    # generation 0 is the initial archive; every later one asks 40 rows
    rows = _rows(full.run_dir)[1:]
    assert [int(r.split(",")[0]) for r in rows] == list(range(7))
    assert [int(r.split(",")[1]) for r in rows] == [40 + 40 * g for g in range(7)]


def test_same_result_with_one_or_two_threads(tmp_path):
    a = load_config("foraging-lrnn-changing-strong", [*SMALL, "evaluation.threads=1"], seed=2)
    b = load_config("foraging-lrnn-changing-strong", [*SMALL, "evaluation.threads=2"], seed=2)
    run_experiment(a, tmp_path / "a", progress="quiet")
    run_experiment(b, tmp_path / "b", progress="quiet")
    assert _rows(tmp_path / "a") == _rows(tmp_path / "b")
    assert _best(tmp_path / "a") == _best(tmp_path / "b")


def test_gaot_settings_of_a_parent_preset_do_not_leak(tmp_path):
    c = load_config("foraging-lrnn-changing", ['algorithm="cma_me"'], seed=1)
    assert c.run.algorithm == "cma_me" and type(c.algorithm).__name__ == "CmaMeParams"


def test_a_gated_selection_reports_the_fittest_candidate_that_passes(tmp_path):
    gate = ["evaluation.select_gate='nest_alternation'", "evaluation.select_gate_min=0.5"]
    c = load_config("foraging-lrnn-changing-strong", [*SMALL, *gate], seed=4)
    run_experiment(c, tmp_path / "g", progress="quiet")
    sel = _best(tmp_path / "g")["selection"]
    values, scores = sel["gate"]["values"], sel["scores"]
    passed = [v >= 0.5 for v in values]
    assert sel["gate"]["passed"] == sum(passed)
    if any(passed):
        want = max(s for s, p in zip(scores, passed, strict=True) if p)
        assert passed[sel["rank"]]
    else:
        want = max(scores)
    assert scores[sel["rank"]] == want == _best(tmp_path / "g")["fitness"]
    # the gate reads the descriptors of the same selection episodes: without it the same
    # candidates get the same scores
    plain = load_config("foraging-lrnn-changing-strong", SMALL, seed=4)
    run_experiment(plain, tmp_path / "p", progress="quiet")
    assert _best(tmp_path / "p")["selection"]["scores"] == scores


def test_restarts_in_a_run_resume_bit_identically(tmp_path):
    more = ["map_elites.restarts=2", "map_elites.initial=30"]
    c = load_config("foraging-lrnn-changing-strong", [*SMALL, *more], seed=3)
    full = run_experiment(c, tmp_path / "full", progress="quiet")
    with pytest.raises(RunStopped):  # stopped at 4: after the second search has started
        run_experiment(c, tmp_path / "part", progress="quiet", stop_after=4)
    resume_run(tmp_path / "part", progress="quiet")
    assert _rows(full.run_dir) == _rows(tmp_path / "part")
    assert _best(full.run_dir) == _best(tmp_path / "part")
    assert _best(full.run_dir)["selection"]["candidates"] == 10  # 5 of each search
    # generation 4 is the second search's random start: 30 initial rows, as generation 0
    evals = [int(r.split(",")[1]) for r in _rows(full.run_dir)[1:]]
    assert evals[0] == 30
    assert [b - a for a, b in zip(evals, evals[1:], strict=False)] == [40, 40, 40, 30, 40, 40]


@pytest.mark.parametrize(
    "override, message",
    [
        ("evaluation.select_gate='alternation'", "evaluation.select_gate: got 'alternation'"),
        ("evaluation.select_gate_min=1.5", "evaluation.select_gate_min: got 1.5"),
        ("map_elites.restarts=7", "map_elites.restarts: got 7; allowed: at most the run's"),
    ],
)
def test_a_bad_gate_is_one_clear_error(tmp_path, override, message):
    from evobrains.params import ConfigError

    with pytest.raises(ConfigError, match=message):
        c = load_config("foraging-lrnn-changing-strong", [*SMALL, override], seed=1)
        run_experiment(c, tmp_path / "x", progress="quiet")
    assert not (tmp_path / "x").exists()

"""The certificates tuned with every weight free: never below their start, only the weights
move, the rows rebuild from their genomes, deterministic, and a rebuilt report reuses them."""

import json

import numpy as np
import pytest

from evobrains.experiments.capi_doya_2005 import tuned
from evobrains.experiments.capi_doya_2005.certificates import certificates_for
from evobrains.experiments.capi_doya_2005.levels import _choice_seeds, _mean_fitness, problem_for
from evobrains.seeding import generator, held_out_seeds, tuning_seeds

SMALL = {"iterations": 2, "population": 4}


@pytest.mark.parametrize("brain", ["ffnn", "grnn", "lrnn"])
def test_tuning_moves_only_the_weights_and_never_loses_to_its_start(brain):
    pr = problem_for(f"foraging-{brain}-changing", seed=0)
    start = next(iter(certificates_for(brain, pr.landmarks).values()))
    seeds = tuning_seeds(0, 6)
    g, s0, s1 = tuned.tune_certificate(pr, brain, start, seeds, generator(0), iterations=3,
                                       population=6, sigma0=0.05)  # fmt: skip
    lay = pr.layout
    free = np.zeros(lay.size, bool)
    for name in tuned.FREE[brain]:
        free[lay.slice(name)] = True
    assert np.array_equal(g[~free], start[~free])  # structure and initial states stay
    assert np.all(g >= lay.low) and np.all(g <= lay.high)
    score = _mean_fitness(pr, seeds)
    assert s0 == pytest.approx(score(start[None])[0])
    assert s1 >= s0 and s1 == pytest.approx(score(g[None])[0])
    if s1 == s0:
        assert np.array_equal(g, start)  # the start kept, not a child that only tied


def test_a_row_is_its_genome_on_the_test_episodes_and_the_build_is_deterministic():
    rows = tuned.tuned_certificates([1], ("changing",), 4, **SMALL)
    assert [r["arm"] for r in rows] == ["changing-ffnn", "changing-grnn", "changing-lrnn"]
    again = tuned.tuned_certificates([1], ("changing",), 4, **SMALL)
    assert json.dumps(rows) == json.dumps(again)
    for r in rows:
        pr = problem_for(f"foraging-{r['arm'].split('-')[1]}-changing", seed=1)
        g = np.array(r["genome"])
        f = pr.evaluate(np.repeat(g[None], 4, axis=0), held_out_seeds(1, 4)[:, None])
        assert r["fitness"] == pytest.approx(float(f.mean()))
        assert r["tuning"] >= r["tuning_start"] and r["sigma0"] in tuned.SIGMAS


def test_the_lrnn_starts_from_its_gain_tuned_certificate_when_that_scores_higher():
    gains = [8.0, 2.0, 9.0, 1.0, 3.0, 6.0]
    ceilings = [{"arm": "changing-lrnn", "seed": 2, "gains": gains}]
    rows = tuned.tuned_certificates([2], ("changing",), 4, ceilings=ceilings, **SMALL)
    (row,) = [r for r in rows if r["arm"] == "changing-lrnn"]
    pr = problem_for("foraging-lrnn-changing", seed=2)
    starts = tuned._starts("lrnn", pr, gains)
    f = _mean_fitness(pr, _choice_seeds(2, tuned.TUNE_EPISODES))(np.stack(list(starts.values())))
    assert set(starts) == {"own", "pose memory", "own, gains tuned"}
    assert row["start"] == list(starts)[int(np.argmax(f))]


def test_a_rebuilt_report_reuses_rows_whose_settings_match(monkeypatch):
    rows = tuned.tuned_certificates([0], ("fixed",), 4, **SMALL)

    def refuse(*a, **k):
        raise AssertionError("tuned again")

    monkeypatch.setattr(tuned, "tune_certificate", refuse)
    assert tuned.tuned_certificates([0], ("fixed",), 4, cached=rows, **SMALL) == rows
    with pytest.raises(AssertionError, match="tuned again"):  # other settings: not reused
        tuned.tuned_certificates([0], ("fixed",), 4, cached=rows, iterations=3, population=4)


def test_tuned_levels_by_hand_and_a_corrupt_file_is_named(tmp_path):
    rows = [{"arm": "changing-ffnn", "fitness": 10.0, "nest_alternation": 0.5},
            {"arm": "changing-ffnn", "fitness": 14.0, "nest_alternation": float("nan")},
            {"arm": "changing-grnn", "fitness": 3.0, "nest_alternation": 1.0}]  # fmt: skip
    lv = tuned.tuned_levels(rows)
    assert lv["changing-ffnn"] == {"fitness": 12.0, "nest_alternation": 0.5, "seeds": 2}
    assert lv["changing-grnn"]["fitness"] == 3.0
    assert tuned.read_tuned(tmp_path) == []
    (tmp_path / "tuned.json").write_text("{not json")
    with pytest.raises(ValueError, match="tuned certificates: .*tuned.json.* not a list of rows"):
        tuned.read_tuned(tmp_path)


def test_the_level_does_not_depend_on_which_arms_were_run(tmp_path):
    from evobrains.experiments.capi_doya_2005 import levels

    def build(arms, ceilings):
        names = {"certificate": "certificate (built)", "scripted": "scripted policy"}
        data = {"ceilings": ceilings, "episodes": 4, "level_names": names,
                "levels": {f"changing-{b}": {} for b in levels.BRAINS}}  # fmt: skip
        out = tmp_path / "-".join(arms)
        out.mkdir()
        tuned.add_level(out, {"arms": arms, "seeds": [3], "quick": True}, data)
        assert list(data["level_names"])[:2] == ["certificate", "tuned"]
        return data["tuned"]

    ran = levels.layout_ceilings([{"arm": "changing-lrnn", "seed": 3}], 4, iterations=4)
    assert build(["changing-lrnn"], ran) == build(["changing-ffnn"], [])


def test_rows_tuned_ahead_of_their_arms_stay_in_the_file(tmp_path):
    from evobrains.experiments.capi_doya_2005 import levels

    ahead = {"arm": "fixed-lrnn", "seed": 3, "fitness": 1.0}
    (tmp_path / "tuned.json").write_text(json.dumps([ahead]))
    names = {"certificate": "certificate (built)", "scripted": "scripted policy"}
    data = {"ceilings": [], "episodes": 4, "level_names": names,
            "levels": {f"changing-{b}": {} for b in levels.BRAINS}}  # fmt: skip
    tuned.add_level(tmp_path, {"arms": ["changing-ffnn"], "seeds": [3], "quick": True},
                              data)  # fmt: skip
    rows = json.loads((tmp_path / "tuned.json").read_text())
    assert rows[-1] == ahead and len(rows) == 4  # three brains of the changing world, then it
    assert ahead not in data["tuned"]


def test_an_environment_tuned_ahead_of_its_arms_shows_its_level(tmp_path):
    """Once tuned.json holds every brain's row of an environment for the seeds, its tuned
    level shows (reused, not tuned again), though none of its arms was run."""
    from evobrains.experiments.capi_doya_2005 import levels

    def build(out, arms, rows=None):
        names = {"certificate": "certificate (built)", "scripted": "scripted policy"}
        data = {"ceilings": [], "episodes": 4, "level_names": names,
                "levels": {f"{e}-{b}": {} for e in levels.ENVS for b in levels.BRAINS}}  # fmt: skip
        out.mkdir()
        if rows is not None:
            (out / "tuned.json").write_text(rows)
        tuned.add_level(out, {"arms": arms, "seeds": [3], "quick": True}, data)
        return data

    ahead = build(tmp_path / "ahead", ["fixed-ffnn"])  # tunes the fixed world's three brains
    rows = json.loads((tmp_path / "ahead" / "tuned.json").read_text())
    assert {r["arm"] for r in rows} == {f"fixed-{b}" for b in levels.BRAINS}
    rows[0]["fitness"] = 99.0  # a reused row is read, not tuned again
    data = build(tmp_path / "run", ["changing-ffnn"], json.dumps(rows))
    for b in levels.BRAINS:
        want = (
            99.0
            if rows[0]["arm"] == f"fixed-{b}"
            else ahead["levels"][f"fixed-{b}"]["tuned"]["fitness"]
        )
        assert data["levels"][f"fixed-{b}"]["tuned"]["fitness"] == want
        assert "tuned" in data["levels"][f"changing-{b}"]
        assert "tuned" not in data["levels"][f"2tactile-{b}"]  # none of its rows held


def test_layout_ceilings_are_reused_only_where_their_key_matches(tmp_path, monkeypatch):
    """ceilings.json: a second build reads its rows (the same numbers, no tuning); a row of
    other settings is measured again; rows of other runs stay in the file."""
    from evobrains.experiments.capi_doya_2005 import levels

    runs = [{"arm": "changing-lrnn", "seed": 3}, {"arm": "changing-ffnn", "seed": 3}]
    other = {"arm": "fixed-lrnn", "seed": 5, "fitness": 1.0}
    (tmp_path / "ceilings.json").write_text(json.dumps([other]))
    first = levels.cached_ceilings(tmp_path, runs, 4, iterations=2)
    assert [(r["arm"], r["seed"]) for r in first] == [("changing-lrnn", 3)]  # LRNN runs only
    assert json.loads((tmp_path / "ceilings.json").read_text()) == [*first, other]

    calls = []
    real = levels.tune_gains
    monkeypatch.setattr(levels, "tune_gains", lambda *a, **k: calls.append(1) or real(*a, **k))
    assert levels.cached_ceilings(tmp_path, runs, 4, iterations=2) == first and calls == []
    again = levels.cached_ceilings(tmp_path, runs, 4, iterations=3)  # other settings: tuned
    assert calls == [1] and again[0]["iterations"] == 3
    stale = {**first[0], "start_digest": "0" * 16, "fitness": 99.0}  # another construction
    assert levels.layout_ceilings(runs, 4, iterations=2, cached=[stale]) == first
    calls.clear()  # two places' rows of one run, pooled by `evobrains archive`:
    assert levels.layout_ceilings(runs, 4, iterations=2, cached=[stale, first[0]]) == first
    assert calls == []  # the row of its own settings is found behind the other
    (tmp_path / "ceilings.json").write_text(json.dumps([stale, first[0], other]))
    assert levels.cached_ceilings(tmp_path, runs, 4, iterations=2) == first and calls == []
    assert json.loads((tmp_path / "ceilings.json").read_text()) == [*first, other]  # pruned

    (tmp_path / "ceilings.json").write_text("[1, 2]")
    with pytest.raises(ValueError, match="layout ceilings: .*ceilings.json.* arm and a seed"):
        levels.cached_ceilings(tmp_path, runs, 4, iterations=2)

"""Capi & Doya beyond the paper: the strong variant, arm subsets, remeasured.json, the four
levels and the readable claims table."""

import json
import subprocess
import sys

import numpy as np
import pytest

from evobrains.config import load_config
from evobrains.experiments.capi_doya_2005 import driver
from evobrains.experiments.capi_doya_2005.variant_files import study_names, study_variant
from evobrains.params import ConfigError

STRONG_PRESET = "foraging-lrnn-changing-strong"


def test_strong_variant_is_the_strong_preset():
    a = load_config(STRONG_PRESET, seed=3).to_dict()
    base = list(study_variant("strong-base").overrides)
    b = load_config("foraging-lrnn-changing", base, seed=3).to_dict()
    for d in (a, b):
        d.pop("description", None)
    assert a == b


@pytest.mark.parametrize("member", ["strong-pool", "strong-sparse-long"])
def test_each_member_of_the_strong_search_is_a_preset_of_the_changing_lrnn(member):
    assert member in driver.resolve_variant("strong").members
    arm = next(a for a in driver.ARMS if a.id == "changing-lrnn")
    a = load_config(f"foraging-lrnn-changing-{member}", seed=3).to_dict()
    b = load_config(arm.preset, driver.arm_overrides(arm, member), seed=3).to_dict()
    for d in (a, b):
        d.pop("description", None)
    assert a == b


def test_strong_focus_is_the_strong_search_with_focus_the_gate_and_twice_the_budget():
    strong = load_config(STRONG_PRESET, seed=3)
    focus = load_config(
        "foraging-lrnn-changing", list(study_variant("strong-focus").overrides), seed=3
    )
    a, b = strong.to_dict(), focus.to_dict()
    assert (a["generations"], b["generations"]) == (1000, 2000)
    assert (a["map_elites"]["focus_share"], b["map_elites"]["focus_share"]) == (0.0, 0.5)
    assert b["map_elites"]["focus_axis"] == 1 and b["map_elites"]["focus_min"] == 0.8
    assert (a["evaluation"]["select_gate"], b["evaluation"]["select_gate"]) == (
        "", "nest_alternation")  # fmt: skip
    for d in (a, b):  # nothing else differs
        d.pop("description", None)
        d.pop("generations")
        for k in ("focus_share", "focus_axis", "focus_min"):
            d["map_elites"].pop(k)
        for k in ("select_gate", "select_gate_min"):
            d["evaluation"].pop(k)
    assert a == b


def test_strong_stage_is_strong_focus_then_a_three_swap_world_where_food_and_water_swap():
    arms = {a.id: a for a in driver.ARMS}
    for arm_id, staged in (("changing-lrnn", True), ("2tactile-grnn", True), ("fixed-lrnn", False)):
        arm = arms[arm_id]
        focus = load_config(arm.preset, driver.arm_overrides(arm, "strong-focus"), seed=1)
        stage = load_config(arm.preset, driver.arm_overrides(arm, "strong-stage"), seed=1)
        a, b = focus.to_dict(), stage.to_dict()
        assert (a["generations"], b["generations"]) == (2000, 2500)
        want = {**a["training"], "swaps": 3, "from_generation": 2001} if staged else a["training"]
        assert b["training"] == want, arm_id
        for d in (a, b):  # nothing else differs
            d.pop("generations")
            d.pop("training")
        assert a == b
    quick = driver.arm_overrides(arms["changing-lrnn"], "strong-stage", quick=True)
    q = load_config("foraging-lrnn-changing", quick).to_dict()  # the stage inside the budget
    assert (q["generations"], q["training"]["from_generation"]) == (12, 7)


def test_strong_exchange_is_strong_focus_with_half_the_changing_episodes_exchanged():
    arms = {a.id: a for a in driver.ARMS}
    for arm_id, exchanged in (("changing-lrnn", True), ("changing-ffnn", True),
                              ("2tactile-grnn", True), ("fixed-lrnn", False)):  # fmt: skip
        arm = arms[arm_id]
        focus = load_config(arm.preset, driver.arm_overrides(arm, "strong-focus"), seed=1)
        exch = load_config(arm.preset, driver.arm_overrides(arm, "strong-exchange"), seed=1)
        a, b = focus.to_dict(), exch.to_dict()
        assert b["training"]["exchange"] == (0.5 if exchanged else 0.0), arm_id
        b["training"]["exchange"] = a["training"]["exchange"]
        assert a == b, arm_id  # nothing else differs


def test_strong_pool_is_strong_stage_keeping_both_archives_chosen_on_the_test_world():
    arms = {a.id: a for a in driver.ARMS}
    for arm_id, pooled in (("changing-lrnn", True), ("fixed-grnn", False)):
        arm = arms[arm_id]
        stage = load_config(arm.preset, driver.arm_overrides(arm, "strong-stage"), seed=1)
        pool = load_config(arm.preset, driver.arm_overrides(arm, "strong-pool"), seed=1)
        a, b = stage.to_dict(), pool.to_dict()
        assert b["map_elites"]["keep_old_archive"] is pooled, arm_id
        assert b["evaluation"]["select_world"] == ("test" if pooled else "search"), arm_id
        b["map_elites"]["keep_old_archive"] = a["map_elites"]["keep_old_archive"]
        b["evaluation"]["select_world"] = a["evaluation"]["select_world"]
        assert a == b, arm_id  # nothing else differs


def test_strong_sparse_is_strong_focus_with_connection_removal():
    arms = {a.id: a for a in driver.ARMS}
    for arm_id in ("changing-lrnn", "fixed-ffnn"):
        arm = arms[arm_id]
        focus = load_config(arm.preset, driver.arm_overrides(arm, "strong-focus"), seed=1)
        sparse = load_config(arm.preset, driver.arm_overrides(arm, "strong-sparse"), seed=1)
        a, b = focus.to_dict(), sparse.to_dict()
        assert (a["map_elites"]["zero_rate"], b["map_elites"]["zero_rate"]) == (0.0, 0.3)
        b["map_elites"]["zero_rate"] = 0.0
        assert a == b, arm_id  # nothing else differs


def test_strong_sparse_long_is_strong_sparse_with_twice_the_generations():
    arm = next(a for a in driver.ARMS if a.id == "changing-lrnn")
    short = load_config(arm.preset, driver.arm_overrides(arm, "strong-sparse"), seed=1)
    long = load_config(arm.preset, driver.arm_overrides(arm, "strong-sparse-long"), seed=1)
    a, b = short.to_dict(), long.to_dict()
    assert (a["generations"], b["generations"]) == (2000, 4000)
    b["generations"] = 2000
    assert a == b  # nothing else differs
    assert study_variant("strong-portfolio-long").members == ("strong-sparse-long", "strong-pool")


def test_the_strong_variants_are_the_variants_named_strong():
    # the report names the search by this prefix (figures.write_report)
    named = {v for v in study_names() if v.startswith("strong")}
    assert named == {v for v in study_names() if study_variant(v).archive}


def test_the_cli_help_names_every_variant(capsys):
    from evobrains.cli import main
    from evobrains.experiments.reproduce import driver as study
    from evobrains.experiments.reproduce import variants

    with pytest.raises(SystemExit):
        main(["reproduce", "--help"])
    # argparse wraps long words at their hyphens: undo that as well as the line breaks
    text = " ".join(capsys.readouterr().out.split()).replace("- ", "-")
    listed = text.split("--variant VARIANT ", 1)[1].split(" --variant-file", 1)[0]
    for paper in ("capi-doya-2005", "zhang-arm", "zhang-transport"):  # only --variant's names
        names = listed.split(f"{paper}: ", 1)[1].split(";", 1)[0]
        assert [v.strip().split(" (")[0] for v in names.split(",")] == list(variants(study(paper)))
    assert "strong (the strongest search measured)" in listed
    assert list(driver.VARIANTS) == ["paper", "strong"]


def test_strong_names_the_best_search_and_a_reproduction_records_what_it_ran(tmp_path, monkeypatch):
    assert driver.resolve_variant("strong").name == "strong-portfolio-long"
    assert driver.resolve_variant("strong-base").name == "strong-base"
    with pytest.raises(ConfigError, match=r"got 'strong-bse'; allowed: paper, .*strong \(= "):
        driver.resolve_variant("strong-bse")
    assert all(driver.resolve_variant(v).archive for v in driver.ALIASES.values())
    # --variant strong runs the portfolio's member searches and records the portfolio's name
    ran = []
    monkeypatch.setattr(driver, "run_jobs", lambda jobs, **kw: ran.extend(p for _, p in jobs))
    monkeypatch.setattr(driver, "choose", lambda *a: None)
    monkeypatch.setattr(driver, "build_report", lambda out, **kw: [])
    driver.reproduce(tmp_path, seeds=1, seed_base=4, quick=True, variant="strong",
                     arms=("changing-lrnn",), progress=False)  # fmt: skip
    assert [p.relative_to(tmp_path).as_posix() for p in ran] == [
        "searches/strong-sparse-long/changing-lrnn-seed4",
        "searches/strong-pool/changing-lrnn-seed4",
    ]
    info = json.loads((tmp_path / "reproduce.json").read_text())
    assert info["variant"] == "strong-portfolio-long"
    assert info["members"] == ["strong-sparse-long", "strong-pool"]
    # the registry (the CLI's way in) records the variant the alias names, so that a
    # directory started with either name continues under the other
    from evobrains.experiments import reproduce as registry

    mod = registry.driver("capi-doya-2005")
    for variant, file in (("strong", None), (None, "strong-portfolio-long"), (None, "strong")):
        arms = ["changing-lrnn"]
        what = registry._what(mod, "capi-doya-2005", 10, 0, False, variant, arms, None, file)
        assert what["variant"] == "strong-portfolio-long" and what["variant_file"] is None
    with pytest.raises(ConfigError, match=r"got 'strog'.*allowed: paper, strong$"):
        registry.check_variant(mod, "capi-doya-2005", "strog")


@pytest.mark.parametrize("variant", [v for v in study_names() if study_variant(v).brains])
def test_strong_variant_maps_memory_where_a_brain_has_it(variant):
    from evobrains.interop import problem_for

    for arm in driver.ARMS:
        cfg = load_config(arm.preset, driver.arm_overrides(arm, variant), seed=0)
        names = problem_for(cfg, seed=0).descriptor_names
        assert cfg.algorithm.descriptors == len(names) == 2
        first = "in_order_visits" if arm.brain == "ffnn" else "memory_information"
        assert names == (first, "nest_alternation"), arm.id
    paper = load_config("foraging-ffnn-fixed", driver.arm_overrides(driver.ARMS[0], "paper"))
    assert paper.to_dict() == load_config("foraging-ffnn-fixed").to_dict()


def test_seed_levels_by_hand():
    from evobrains.experiments.capi_doya_2005.levels import seed_levels, seed_levels_summary

    runs = [
        {"arm": "changing-lrnn", "seed": 1, "fitness": 15.0, "nest_alternation": 0.9,
         "episodes": 100},
        {"arm": "changing-lrnn", "seed": 0, "fitness": 18.0, "nest_alternation": 0.89,
         "episodes": 300},
        {"arm": "changing-lrnn", "seed": 2, "fitness": 11.9, "nest_alternation": 1.0,
         "episodes": 200},
        {"arm": "fixed-ffnn", "seed": 0, "fitness": 20.0, "nest_alternation": float("nan"),
         "episodes": 50},
    ]  # fmt: skip
    rows = seed_levels(runs)
    assert [(r["arm"], r["seed"], r["level"]) for r in rows] == [
        ("changing-lrnn", 0, "intermediate"), ("changing-lrnn", 1, "bar"),
        ("changing-lrnn", 2, "below"), ("fixed-ffnn", 0, "below"),
    ]  # fmt: skip
    text = seed_levels_summary(rows)
    assert "changing-lrnn: 1 of 3 seeds at the bar" in text and "2 at least at the inter" in text
    assert "median 200 episodes" in text and "fixed-ffnn: 0 of 1" in text
    assert "(fitness >= 15 with nest alternation >= 0.9)" in text


def test_with_two_tactile_units_the_levels_ask_half_the_fitness():
    """A cycle earns 2 there, not 4 (no nest reward): the same behaviour scores half, and the
    thresholds halve; the alternation asked is the same."""
    from evobrains.experiments.capi_doya_2005.levels import levels_for, seed_levels
    from evobrains.experiments.capi_doya_2005.levels import seed_levels_summary as summary

    assert levels_for("changing-lrnn") == levels_for("fixed-ffnn") == (
        ("bar", 15.0, 0.9), ("intermediate", 12.0, 0.7))  # fmt: skip
    assert levels_for("2tactile-grnn") == (("bar", 7.5, 0.9), ("intermediate", 6.0, 0.7))
    runs = [{"arm": "2tactile-lrnn", "seed": s, "fitness": f, "nest_alternation": a,
             "episodes": 10} for s, (f, a) in enumerate([(8.0, 0.99), (7.4, 1.0), (6.0, 0.7),
                                                         (16.0, 0.69)])]  # fmt: skip
    assert [r["level"] for r in seed_levels(runs)] == ["bar", "intermediate", "intermediate",
                                                       "below"]  # fmt: skip
    assert "(fitness >= 7.5 with nest alternation >= 0.9)" in summary(seed_levels(runs))
    with pytest.raises(ValueError, match="arm: got 'windy-lrnn'"):
        levels_for("windy-lrnn")


def test_order_summary_by_hand():
    from evobrains.experiments.capi_doya_2005.levels import order_summary

    def row(cert=None, search=None, compare=None):
        out = {"scripted": {"fitness": 24.0}}
        for k, v in (("certificate", cert), ("search", search), ("compare", compare)):
            if v is not None:
                out[k] = {"fitness": v, "nest_alternation": 0.5}
        return out

    levels = {
        "fixed-ffnn": row(17.7, 5.0), "fixed-grnn": row(14.9, 4.0), "fixed-lrnn": row(17.6, 3.0),
        "changing-ffnn": row(7.7, 1.0, 9.0),
        "changing-grnn": row(14.3, 1.5, 12.0), "changing-lrnn": row(17.5, 1.4, 17.3),
    }  # fmt: skip
    names = {"certificate": "cert", "search": "paper", "compare": "strong", "scripted": "s"}
    fixed, changing, note = order_summary(levels, names).split("\n\n")
    assert fixed == ("Fixed environment. cert: LRNN > GRNN > FFNN does not hold in the means "
                     "(ffnn 17.7, grnn 14.9, lrnn 17.6); paper: LRNN > GRNN > FFNN does not hold "
                     "in the means (ffnn 5.0, grnn 4.0, lrnn 3.0); strong: not measured in this "
                     "environment.")  # fmt: skip
    assert "more than noise is the changing-order claim's test" in note
    assert (
        "cert: LRNN > GRNN > FFNN holds in the means (ffnn 7.7, grnn 14.3, lrnn 17.5)" in changing
    )
    assert (
        "strong: LRNN > GRNN > FFNN holds in the means (ffnn 9.0, grnn 12.0, lrnn 17.3)" in changing
    )
    levels["fixed-grnn"]["certificate"]["fitness"] = 17.7  # the FFNN's, embedded: a tie
    levels["fixed-lrnn"]["certificate"]["fitness"] = 18.0
    assert ("cert: LRNN > GRNN > FFNN does not hold in the means (ffnn 17.7, grnn 17.7, "
            "lrnn 18.0)") in order_summary(levels, names)  # fmt: skip
    del levels["changing-ffnn"]["certificate"]  # missing is not 0
    assert "cert: not all three brains measured (grnn 14.3, lrnn 17.5)" in order_summary(
        levels, names
    )
    # a third environment gets its own line, under its own name
    two = {"2tactile-ffnn": row(2.2), "2tactile-grnn": row(2.2), "2tactile-lrnn": row(8.0)}
    assert order_summary({**levels, **two}, names).split("\n\n")[2] == (
        "2 tactile units, no nest reward (changing). cert: LRNN > GRNN > FFNN does not hold "
        "in the means (ffnn 2.2, grnn 2.2, lrnn 8.0); paper: not measured in this "
        "environment; strong: not measured in this environment.")  # fmt: skip
    from evobrains.experiments.capi_doya_2005.levels import levels_table

    levels["fixed-lrnn"]["certificate"]["constructions"] = {"own": 5, "pose memory": 5}
    rows = {r["arm"]: r for r in levels_table(levels, names)}
    assert rows["fixed-lrnn"]["cert"] == "18.0 (0.50)" and rows["changing-ffnn"]["cert"] == "-"
    assert rows["fixed-lrnn"]["certificate built as"] == "own (5), pose memory (5)"
    assert rows["fixed-grnn"]["certificate built as"] == "-"  # every row has every column
    # a reproduction in progress: a level on fewer seeds says so and is not compared
    for arm, n in (("changing-ffnn", 10), ("changing-grnn", 10), ("changing-lrnn", 1)):
        levels[arm]["compare"]["seeds"] = n
    assert ("strong: not compared until every brain has as many seeds (seeds: ffnn 10, "
            "grnn 10, lrnn 1)") in order_summary(levels, names)  # fmt: skip
    rows = {r["arm"]: r for r in levels_table(levels, names)}
    assert rows["changing-lrnn"]["strong"] == "17.3 (0.50) [1 of 10 seeds]"
    assert rows["changing-grnn"]["strong"] == "12.0 (0.50)"


def test_the_report_counts_only_the_claims_measured():
    from types import SimpleNamespace as C

    from evobrains.experiments.capi_doya_2005.figures import _held_sentence

    two = [C(passed=True), C(passed=False)]
    assert _held_sentence(1, two, {"not_measured": []}) == "1 of 2 claims hold."
    assert _held_sentence(1, two, {"not_measured": ["two-tactile"]}) == (
        "1 of the 2 claims measured hold; the other 1 of the 3 wait for their arms (two-tactile)."
    )
    assert _held_sentence(0, [], {"not_measured": ["a", "b"]}).startswith(
        "None of the 2 claims is measured yet"
    )


def test_the_cli_says_no_claim_is_measured_rather_than_none_holds(capsys):
    from pathlib import Path
    from types import SimpleNamespace as C

    from evobrains.cli import _print_claims

    _print_claims([], Path("out"))
    assert capsys.readouterr().out.startswith("no claim measured yet")
    _print_claims([C(passed=True, id="a", claim="A")], Path("out"))
    assert capsys.readouterr().out.startswith("1/1 claims hold")


def test_fitness_curves_of_runs_of_different_lengths_share_the_run():
    from evobrains.experiments.capi_doya_2005.figures import _curves

    def run(gens, values):
        return {"metrics": {"generation": np.array(gens), "mean": np.array(values, float)}}

    same = [run([0, 1, 2], [0, 1, 2]), run([0, 1, 2], [2, 2, 2])]
    x, ys = _curves(same, "mean", share=False)
    assert x.tolist() == [0, 1, 2] and ys.tolist() == [[0, 1, 2], [2, 2, 2]]
    # a portfolio's members: 2500 and 4000 generations, read on the share of each run
    x, ys = _curves([run([0, 2500], [0.0, 10.0]), run([0, 2000, 4000], [0.0, 8.0, 8.0])],
                    "mean", share=True)  # fmt: skip
    assert x[0] == 0.0 and x[-1] == 1.0 and ys.shape == (2, x.size)
    mid = int(np.argmin(np.abs(x - 0.5)))
    assert ys[0, mid] == pytest.approx(5.0) and ys[1, mid] == pytest.approx(8.0)


def test_confirmation_episodes_are_none_of_the_others_and_read_the_level_by_hand():
    from evobrains import seeding
    from evobrains.experiments.capi_doya_2005.levels import seed_levels, seed_levels_summary

    conf = seeding.confirmation_seeds(4, 200)
    others = np.concatenate([seeding.held_out_seeds(4, 200), seeding.selection_seeds(4, 200),
                             seeding.tuning_seeds(4, 200)])  # fmt: skip
    assert np.unique(conf).size == 200 and not np.isin(conf, others).any()
    assert np.array_equal(seeding.confirmation_seeds(4, 20), conf[:20])  # prefix-stable
    runs = [
        {"arm": "changing-lrnn", "seed": 0, "fitness": 15.5, "nest_alternation": 0.92,
         "episodes": 10},
        {"arm": "changing-lrnn", "seed": 1, "fitness": 16.0, "nest_alternation": 0.95,
         "episodes": 10},
    ]  # fmt: skip
    confirmed = [
        {"arm": "changing-lrnn", "seed": 0, "episodes": 200, "fitness": 14.21,
         "fitness_se": 0.2, "nest_alternation": 0.9, "level": "intermediate"},
        {"arm": "changing-lrnn", "seed": 1, "episodes": 200, "fitness": 16.5,
         "fitness_se": 0.2, "nest_alternation": 0.96, "level": "bar"},
    ]  # fmt: skip
    rows = seed_levels(runs, None, confirmed)
    key = "on 200 more episodes: fitness / alternation / level"
    assert [r[key] for r in rows] == ["14.21 / 0.90 / intermediate", "16.50 / 0.96 / bar"]
    assert [r["level"] for r in rows] == ["bar", "bar"]  # the test episodes' reading
    text = seed_levels_summary(rows)
    assert "2 of 2 seeds at the bar" in text
    assert "On 200 more episodes (never the test episodes" in text
    assert "1 at the bar, 2 at least intermediate" in text


def test_unknown_arm_is_one_clear_error(tmp_path):
    with pytest.raises(ConfigError, match=r"--arms: got 'changing-lrn'; allowed: .*changing-lrnn"):
        driver.reproduce(tmp_path, seeds=1, seed_base=0, quick=True, arms=("changing-lrn",))
    r = subprocess.run(
        [sys.executable, "-m", "evobrains.cli", "reproduce", "zhang-arm", "--arms", "x",
         "--out", str(tmp_path / "z")],
        capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 2 and "--arms" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.slow
@pytest.mark.ci
def test_quick_strong_subset(tmp_path):
    out = tmp_path / "q"
    claims = driver.reproduce(out, seeds=2, seed_base=0, quick=True, variant="strong-base",
                              arms=("changing-lrnn",), progress=False)  # fmt: skip
    # the claims that read the changing LRNN alone; the others need other arms
    assert [c.id for c in claims] == ["memory-encodes-goal", "hardware-90ms", "sequence-evolved"]
    assert set(claims[0].deciding) == {
        "median(changing.memory_accuracy.lrnn) >= 0.8",
        "median(changing.memory_gain.lrnn) >= 0.2",
    }
    rows = json.loads((out / "remeasured.json").read_text())
    keys = {"arm", "seed", "fitness", "in_order_visits", "wrong_visits", "in_order_fraction",
            "in_order_fraction_pooled", "nest_alternation", "swap_first_visit", "cycles",
            "episodes"}  # fmt: skip
    assert [r["seed"] for r in rows] == [0, 1] and all(keys <= set(r) for r in rows)
    assert all(0 <= r["swap_first_visit"] <= 1 for r in rows)  # 4 test episodes, 8 swaps
    # 1000 initial + 12 generations of 60 rows, 3 episodes each, + 30 x 20 selection episodes
    assert all(r["episodes"] == (1000 + 12 * 60) * 3 + 30 * 20 for r in rows)
    levels = json.loads((out / "levels.json").read_text())
    assert levels["changing-lrnn"]["certificate"]["fitness"] > 10
    assert "search" in levels["changing-lrnn"] and "search" not in levels["fixed-ffnn"]
    page = (out / "report.html").read_text()
    assert "What each brain can represent" in page and "<details>" in page
    assert "Not measured" in page and "changing-order" in page
    assert "of the 3 claims measured hold; the other 4 of the 7 wait for their arms" in page
    assert "Seeds at the bar" in page and "95 % interval of the share over layouts" in page
    assert "Per seed: the level each search reached" in page and "of 2 seeds at the bar" in page
    assert all({"hidden_goal_accuracy", "memory_goal_accuracy", "goal_baseline"} <= set(r)
               for r in rows)  # fmt: skip
    assert "next target from hidden / memory / baseline" in page
    ceilings = json.loads((out / "ceilings.json").read_text())
    assert [(c["arm"], c["seed"]) for c in ceilings] == [("changing-lrnn", 0), ("changing-lrnn", 1)]
    assert all(c["fitness"] > 10 and len(c["gains"]) == 6 for c in ceilings)
    assert "ceiling (tuned certificate)" in page and "Layout ceilings" in page
    # the tuned level: every brain of the environments run, from its best start on the layout
    tuned = json.loads((out / "tuned.json").read_text())
    assert [(t["arm"], t["seed"]) for t in tuned] == [
        (f"changing-{b}", s) for b in ("ffnn", "grnn", "lrnn") for s in (0, 1)]  # fmt: skip
    assert all(t["tuning"] >= t["tuning_start"] for t in tuned)
    for arm in ("changing-ffnn", "changing-grnn", "changing-lrnn"):
        mine = [t["fitness"] for t in tuned if t["arm"] == arm]
        assert levels[arm]["tuned"]["fitness"] == pytest.approx(sum(mine) / 2)
    assert "tuned" not in levels["fixed-lrnn"] and "certificate (tuned)" in page
    top = {t["seed"]: t["fitness"] for t in tuned if t["arm"] == "changing-lrnn"}
    md = (out / "report.md").read_text()
    assert all(f"| {top[s]:g} |" in md or f"| {round(top[s], 2):g} |" in md for s in top)
    confirmed = json.loads((out / "confirmed.json").read_text())
    assert [(c["arm"], c["seed"], c["episodes"]) for c in confirmed] == [
        ("changing-lrnn", 0, 8), ("changing-lrnn", 1, 8)]  # fmt: skip
    assert all(c["level"] in ("bar", "intermediate", "below") for c in confirmed)
    assert "on 8 more episodes: fitness / alternation / level" in page


@pytest.mark.slow
@pytest.mark.ci
def test_quick_strong_portfolio_chooses_on_selection_episodes(tmp_path):
    """Two member searches per seed; the reported run is the one whose genome scored higher
    on the selection episodes (with the alternation gate), copied to runs/, and its
    remeasured episodes are both searches'."""
    from evobrains.experiments import reproduce as registry
    from evobrains.experiments.capi_doya_2005 import portfolio

    out = tmp_path / "p"
    registry.reproduce(
        "capi-doya-2005",
        out,
        seeds=1,
        quick=True,
        variant_file="strong-portfolio",
        arms=["changing-lrnn"],
        progress=False,
    )
    members = study_variant("strong-portfolio").members
    readings = {}
    for m in members:
        best = json.loads((portfolio.member_dir(out, m, "changing-lrnn", 0) / "best.json")
                          .read_text())  # fmt: skip
        gate = best["selection"].get("gate")
        readings[m] = (gate is None or gate["passed"] > 0, best["fitness"], best["genome"])
    gated = [m for m in members if readings[m][0]] or list(members)
    want = max(gated, key=lambda m: readings[m][1])
    (row,) = json.loads((out / "portfolio.json").read_text())
    assert row["chosen"] == want and set(row["members"]) == set(members)
    reported = json.loads((out / "runs" / "changing-lrnn-seed0" / "best.json").read_text())
    assert reported["genome"] == readings[want][2] and reported["portfolio"]["chosen"] == want
    (again,) = json.loads((out / "remeasured.json").read_text())
    assert again["episodes"] == sum(r["episodes"] for r in row["members"].values())
    assert again["search"] == want  # and the report's per-seed table names it
    assert f"<td class=short>{want}</td>" in (out / "report.html").read_text()
    # the report shows the choice: each member's selection score and gate, and the winner
    md = (out / "report.md").read_text()
    cells = [f"{readings[m][1]:.2f}, {'yes' if readings[m][0] else 'no'}" for m in members]
    assert f"| changing-lrnn | 0 | {cells[0]} | {cells[1]} | {want} |" in md
    sparse = (1000 + 12 * 60) * 3 + 30 * 20  # strong-sparse's quick budget, as in the test above
    assert row["members"]["strong-sparse"]["episodes"] == sparse
    assert again["episodes"] > sparse
    info = json.loads((out / "reproduce.json").read_text())
    assert info["variant"] == "strong-portfolio" and info["members"] == list(members)
    # its archive (evobrains archive: the runs without checkpoints) reports the same, and a
    # copy of it without one member run runs only that one and chooses the same again
    import shutil

    from evobrains.experiments.archive import archive

    done = archive(out, tmp_path / "arc")  # runs/ holds the choice's copy: rebuilt, not kept
    assert sorted(done.copied) == sorted(f"searches/{m}/changing-lrnn-seed0" for m in members)
    assert not (tmp_path / "arc" / "runs").exists()
    registry.build_report(tmp_path / "arc")
    for f in ("remeasured.json", "claims.json"):
        assert (tmp_path / "arc" / f).read_bytes() == (out / f).read_bytes(), f
    work = tmp_path / "work"
    shutil.copytree(tmp_path / "arc", work)
    shutil.rmtree(portfolio.member_dir(work, members[1], "changing-lrnn", 0))
    registry.resume(work, progress=False)
    assert not (portfolio.member_dir(work, members[0], "changing-lrnn", 0) / "checkpoint").exists()
    for f in ("remeasured.json", "claims.json", "portfolio.json"):
        assert (work / f).read_bytes() == (out / f).read_bytes(), f


def test_a_portfolio_has_no_overrides_of_its_own():
    arm = next(a for a in driver.ARMS if a.id == "changing-lrnn")
    with pytest.raises(ConfigError, match="a portfolio; allowed: one of its member variants"):
        driver.arm_overrides(arm, "strong-portfolio")


def test_the_claims_of_both_searches_side_by_side(tmp_path):
    from evobrains.experiments.capi_doya_2005.levels import claims_side_by_side
    from evobrains.experiments.claims import Claim, write_claims

    paper = [Claim("changing-order", "LRNN > GRNN > FFNN", {}, False,
                   deciding={"p": [0.6473, 0.455]}),
             Claim("memory-encodes-goal", "memory", {}, False,
                   deciding={"median accuracy": 0.5831})]  # fmt: skip
    write_claims(tmp_path / "claims.json", paper)
    here = [Claim("memory-encodes-goal", "memory", {}, True, deciding={"median accuracy": 0.81})]
    rows = claims_side_by_side(here, str(tmp_path), "strong-portfolio-long", "paper")
    assert rows == [
        {"claim": "changing-order", "strong-portfolio-long (this run)": "not measured",
         "paper (compared)": "does not hold (p [0.647, 0.455])"},
        {"claim": "memory-encodes-goal",
         "strong-portfolio-long (this run)": "holds (median accuracy 0.81)",
         "paper (compared)": "does not hold (median accuracy 0.583)"},
    ]  # fmt: skip
    assert claims_side_by_side(here, None, "strong", "paper") == []
    assert claims_side_by_side(here, str(tmp_path / "none"), "strong", "paper") == []


def test_state_goal_accuracy_reads_the_hidden_units_and_the_memory_alike():
    from evobrains.experiments.capi_doya_2005.claims import state_goal_accuracy

    rng = np.random.default_rng(3)

    def trace(memory_units):
        goal = np.repeat(rng.integers(0, 3, size=50), 8)  # (400,) targets held a while
        hidden = np.stack([(goal == 0) * 0.9, np.full(goal.size, 0.2)], axis=1)
        memory = (goal[:, None] == 1).astype(float) if memory_units else np.zeros((400, 0))
        return {"goal": goal, "hidden": hidden, "memory": memory}

    grnn = state_goal_accuracy([trace(False) for _ in range(6)])
    assert grnn["memory_goal_accuracy"] is None  # no memory units to read
    # hidden unit 0 tells food from the rest, not water from the nest: about 2/3 right
    assert 0.55 < grnn["hidden_goal_accuracy"] < 0.8
    assert grnn["hidden_goal_accuracy"] > grnn["goal_baseline"] + 0.2
    lrnn = state_goal_accuracy([trace(True) for _ in range(6)])
    assert lrnn["memory_goal_accuracy"] is not None
    assert lrnn["memory_goal_accuracy"] > lrnn["goal_baseline"] + 0.1
    flat = state_goal_accuracy([{**trace(False), "hidden": np.full((400, 2), 0.2)}] * 4)
    assert flat["hidden_goal_accuracy"] == flat["goal_baseline"]  # a constant state: nothing


def test_report_compare_shows_another_reproduction_beside_this_one(tmp_path, capsys):
    """`evobrains report DIR --compare OTHER`: the compared search's level and claims join the
    report, and reproduce.json keeps the comparison for the reports after; misuse exits 2."""
    from evobrains import cli

    paper, strong = tmp_path / "paper", tmp_path / "strong"
    driver.reproduce(paper, seeds=1, seed_base=0, quick=True, arms=("changing-lrnn",),
                     progress=False)  # fmt: skip
    driver.reproduce(strong, seeds=1, seed_base=0, quick=True, variant="strong-base",
                     arms=("changing-lrnn",), progress=False)  # fmt: skip
    assert "compare" not in json.loads((strong / "reproduce.json").read_text())
    assert cli.main(["report", "--quiet", str(strong), "--compare", str(paper)]) == 0
    info = json.loads((strong / "reproduce.json").read_text())
    assert info["compare"] == str(paper.resolve()) and info["compare_variant"] == "paper"
    levels = json.loads((strong / "levels.json").read_text())
    mine = json.loads((paper / "remeasured.json").read_text())[0]["fitness"]
    assert levels["changing-lrnn"]["compare"]["fitness"] == pytest.approx(mine)
    page = (strong / "report.html").read_text()
    assert "paper search (compared)" in page and "paper (compared)" in page
    assert cli.main(["report", "--quiet", str(strong)]) == 0  # the comparison is kept
    assert "paper search (compared)" in (strong / "report.html").read_text()
    capsys.readouterr()
    assert cli.main(["report", str(strong), "--compare", str(tmp_path / "none")]) == 2
    assert "--compare: got" in capsys.readouterr().err
    run = next((paper / "runs").iterdir())
    assert cli.main(["report", str(run), "--compare", str(paper)]) == 2
    assert "only with a reproduction directory" in capsys.readouterr().err

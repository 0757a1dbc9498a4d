"""The changing-environment claims under a quality-diversity search: read on the reported
genomes (their confirmation episodes) and the archive's best, never on the archive's mean
(hand-made runs, judged by the study's registry)."""

from types import SimpleNamespace

import numpy as np

from evobrains.experiments.capi_doya_2005.explain import explain
from evobrains.experiments.capi_doya_2005.qd_readings import (
    archive_order_and_rise,
    archive_search,
)
from evobrains.experiments.capi_doya_2005.registry import REGISTRY
from evobrains.experiments.verdicts import judge


def archive_changing_claims(R):
    """changing-order and convergence judged on the archive reading of ``R``'s three arms."""
    runs = {b: R[f"changing-{b}"] for b in ("ffnn", "grnn", "lrnn")}
    claims, _ = judge(REGISTRY, archive_order_and_rise(runs), reading="archive")
    by_id = {c.id: c for c in claims}
    return by_id["changing-order"], by_id["convergence"]


def med(claim):
    return {b: claim.measured[f"changing.t90_share_median.{b}"] for b in ("ffnn", "grnn", "lrnn")}


def run(algorithm, fitness, rise_at, archive_mean=1.0, generations=100, stage=0):
    """A run whose archive best steps from 0 to 10 at generation ``rise_at`` (a late training
    stage from generation ``stage``, when > 0)."""
    gen = np.arange(1, generations + 1)
    best = np.where(gen >= rise_at, 10.0, 0.0)
    training = SimpleNamespace(from_generation=stage)
    return {
        "config": SimpleNamespace(
            run=SimpleNamespace(algorithm=algorithm), sections={"training": training}
        ),
        "stats": {
            "fitness": float(fitness),
            "fitness_sd": 1.0,
            "correct_visits": 10.0,
            "wrong_visits": 2.0,
            "in_order_fraction": 0.8,
            "nest_alternation": 0.7,
        },
        "best": {"fitness": float(fitness) + 2},
        "confirm": {"fitness": float(fitness), "nest_alternation": 0.7},
        "policies": {"scripted": 23.0, "idle": 0.0},
        "metrics": {"generation": gen, "best": best, "mean": np.full(gen.size, archive_mean)},
    }


def arms(fit, rise, archive_mean=None, algorithm="map_elites", generations=100):
    archive_mean = archive_mean or {"ffnn": 1.0, "grnn": 1.0, "lrnn": 1.0}
    return {
        f"changing-{b}": [run(algorithm, f, rise[b], archive_mean[b], generations) for f in fit[b]]
        for b in fit
    }


ORDERED = {"ffnn": [5, 6, 7, 8, 9], "grnn": [10, 11, 12, 13, 14], "lrnn": [15, 16, 17, 18, 19]}
CHANGING = ("changing-ffnn", "changing-grnn", "changing-lrnn")


def test_only_searches_with_an_archive_are_read_this_way():
    rise = {"ffnn": 10, "grnn": 30, "lrnn": 50}
    assert archive_search(arms(ORDERED, rise), CHANGING)
    assert archive_search(arms(ORDERED, rise, algorithm="cma_me"), CHANGING)
    assert not archive_search(arms(ORDERED, rise, algorithm="gaot"), CHANGING)
    mixed = {
        **arms(ORDERED, rise),
        "changing-ffnn": arms(ORDERED, rise, algorithm="gaot")["changing-ffnn"],
    }
    assert not archive_search(mixed, CHANGING)
    assert not archive_search({}, CHANGING)


def test_order_is_decided_by_the_reported_genomes_not_the_archive_mean():
    # archive means in the opposite order: a reading of them would refuse the claim
    upside_down = {"ffnn": 9.0, "grnn": 5.0, "lrnn": 1.0}
    rise = {"ffnn": 10, "grnn": 30, "lrnn": 50}
    order, convergence = archive_changing_claims(arms(ORDERED, rise, upside_down))
    assert order.id == "changing-order" and order.passed and order.source == "ours"
    # five seeds each, every LRNN above every GRNN: exact one-sided p = 1 / C(10, 5)
    lg = order.measured["conditions"][0]
    assert np.isclose(lg["p"], 1 / 252, rtol=0.2) and lg["a12"] == 1.0 and lg["diff"] == 5.0
    assert order.measured["changing.order_fitness.ffnn"] == [5, 6, 7, 8, 9]
    # t90: first generation at 90 % of the rise, as a share of the 100 generations
    assert med(convergence) == {"ffnn": 0.1, "grnn": 0.3, "lrnn": 0.5}
    assert convergence.measured["changing.late_rise_share_median"] == 0.0
    assert convergence.passed
    assert convergence.deciding["changing.t90_share_median.ffnn <= 0.2"] == 0.1
    assert order.registry_sha256 == REGISTRY.sha256


def test_each_condition_of_convergence_can_fail_it():
    base = {"ffnn": 10, "grnn": 30, "lrnn": 50}
    slow_ffnn = archive_changing_claims(arms(ORDERED, {**base, "ffnn": 25}))[1]
    assert not slow_ffnn.passed and med(slow_ffnn)["ffnn"] == 0.25
    lrnn_first = archive_changing_claims(arms(ORDERED, {**base, "lrnn": 5}))[1]
    assert not lrnn_first.passed
    late = archive_changing_claims(arms(ORDERED, {"ffnn": 10, "grnn": 90, "lrnn": 95}))[1]
    assert not late.passed and late.measured["changing.late_rise_share_median"] == 1.0
    grnn_best = {**ORDERED, "grnn": [20, 21, 22, 23, 24]}
    order, conv = archive_changing_claims(arms(grnn_best, base))
    ends_best = [o for o in conv.measured["conditions"] if o["test"] == "compare"]
    assert not order.passed and not conv.passed and not ends_best[1]["passed"]


def test_the_shares_are_of_each_run_own_length():
    # a 4000-generation run rising at 400 and a 100-generation one rising at 10: both 0.1
    R = arms(ORDERED, {"ffnn": 10, "grnn": 30, "lrnn": 50})
    R["changing-ffnn"][0] = run("map_elites", 5, 400, generations=4000)
    assert archive_order_and_rise({"ffnn": R["changing-ffnn"]})["changing.t90_share.ffnn"][0] == 0.1


def test_explanations_say_what_was_read():
    R = arms({**ORDERED, "grnn": [20, 21, 22, 23, 24]}, {"ffnn": 25, "grnn": 30, "lrnn": 50})
    why = explain(archive_changing_claims(R), {"runs": R})
    assert "reported genomes' fitness on their confirmation episodes" in why["changing-order"]
    assert "FFNN 7.0, GRNN 22.0, LRNN 17.0" in why["changing-order"]
    assert "archive's best" in why["convergence"]
    # the failed conditions, as the registry states them, with what was measured
    assert "changing.t90_share_median.ffnn <= 0.2 is not met (measured 0.25)" in why["convergence"]
    assert (
        "mean(changing.order_fitness.lrnn) > mean(changing.order_fitness.grnn) is not met"
        in why["convergence"]
    )


def test_the_luck_paragraph_names_the_selection_not_lazy_evaluation():
    R = arms({**ORDERED, "grnn": [20, 21, 22, 23, 24]}, {"ffnn": 25, "grnn": 30, "lrnn": 50})
    text = explain(archive_changing_claims(R), {"runs": R})["changing-order"]
    assert "The search chose its reported genome on its selection episodes" in text
    assert "Lazy evaluation" not in text
    assert "FFNN 9.0 stored vs 7.0 re-measured" in text  # best.json is fitness + 2 here


def test_a_best_that_does_not_rise_has_no_rise_time():
    # re-scoring can pull a lucky start down: the best ends lower than it began
    R = arms(ORDERED, {"ffnn": 10, "grnn": 30, "lrnn": 50})
    for r in R["changing-ffnn"]:
        r["metrics"]["best"] = np.where(r["metrics"]["generation"] >= 80, 3.0, 5.0)
    conv = archive_changing_claims(R)[1]
    assert np.isnan(med(conv)["ffnn"]) and not conv.passed
    rises = archive_order_and_rise({b: R[f"changing-{b}"] for b in ("ffnn", "grnn", "lrnn")})
    assert [rises[f"changing.runs_without_rise.{b}"] for b in ("ffnn", "grnn", "lrnn")] == [5, 0, 0]
    assert "no FFNN run's archive best rose" in explain([conv], {"runs": R})["convergence"]
    # one run without a rise is left out of its brain's median, the others still count
    R = arms(ORDERED, {"ffnn": 10, "grnn": 30, "lrnn": 50})
    R["changing-ffnn"][0]["metrics"]["best"][:] = 4.0
    conv = archive_changing_claims(R)[1]
    assert med(conv)["ffnn"] == 0.1 and conv.passed


def test_only_the_paper_world_counts_when_a_late_stage_rebuilds_the_archive():
    # strong-pool: 2000 generations in the paper's world, then 500 in a three-swap world,
    # where the rebuilt archive's best starts low again
    R = arms(ORDERED, {"ffnn": 10, "grnn": 30, "lrnn": 50})
    for b, at in (("ffnn", 100), ("grnn", 600), ("lrnn", 1000)):
        R[f"changing-{b}"] = [
            run("map_elites", f, at, generations=2500, stage=2001) for f in ORDERED[b]
        ]
        for r in R[f"changing-{b}"]:
            r["metrics"]["best"][2000:] = 2.0
    conv = archive_changing_claims(R)[1]
    assert med(conv) == {"ffnn": 0.05, "grnn": 0.3, "lrnn": 0.5}
    assert conv.measured["changing.late_rise_share_median"] == 0.0 and conv.passed


def test_the_memory_paragraph_says_where_the_sequence_followers_keep_the_phase():
    from evobrains.experiments.capi_doya_2005.explain import _where_the_phase_is

    def row(seed, alt, mem, hid, arm="changing-lrnn"):
        return {
            "arm": arm,
            "seed": seed,
            "nest_alternation": alt,
            "memory_goal_accuracy": mem,
            "hidden_goal_accuracy": hid,
        }

    loops = [row(0, 0.5, 0.6, 0.5), row(1, 0.95, 0.9, 0.5), row(2, 0.3, 0.5, 0.4)]
    assert "no reason to hold it in memory" in _where_the_phase_is(loops)
    follow = [
        row(0, 0.95, 0.98, 0.5),
        row(1, 0.92, 0.5, 0.52),
        row(2, 0.99, 0.74, 0.8),
        row(3, 0.4, 0.6, 0.5),
        row(0, 0.99, None, 0.9, arm="changing-grnn"),
    ]
    text = _where_the_phase_is(follow)
    assert "Of the 3 seeds whose LRNN alternates at the nest >= 90 % of the time, 1 name" in text
    assert "(seed 1 50 % (hidden units 52 %), seed 2 74 % (hidden units 80 %))" in text
    assert _where_the_phase_is(follow[:1]).endswith("(accuracy >= 80 %).")

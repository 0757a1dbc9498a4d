"""The two Zhang et al. studies judged by their claims registries: each registry loads with its
seed sets, every claim is judged from the study's own measurements, and hand-made
measurements give, through the evaluator, the verdicts the rules gave when they were code
(cases that pass and that fail each claim)."""

from types import SimpleNamespace

import numpy as np
import pytest

from evobrains.active import ActiveParams, run_method
from evobrains.experiments.verdicts import judge
from evobrains.experiments.zhang_arm import claims as arm_claims
from evobrains.experiments.zhang_arm import driver as arm_driver
from evobrains.experiments.zhang_transport import claims as zt_claims
from evobrains.experiments.zhang_transport import driver as zt_driver
from evobrains.worlds.arm import Arm, ArmParams
from evobrains.worlds.transport import STAT_NAMES

ARM, ZT = arm_claims.REGISTRY, zt_claims.REGISTRY


def verdicts(registry, m, reading):
    claims, missing = judge(registry, m, reading=reading)
    return {c.id: c.passed for c in claims}, missing


@pytest.mark.parametrize(
    "registry, default", [(ARM, arm_driver.DEFAULT_SEEDS), (ZT, zt_driver.DEFAULT_SEEDS)]
)
def test_registries_hold_the_seed_sets_and_say_whose_each_threshold_is(registry, default):
    sets = registry.seed_sets
    firsts = [(s.first, s.count) for s in sets.values()]
    assert firsts == [(0, default), (100, default), (200, default)]
    assert list(sets) == ["development", "tuning", "evaluation"]
    assert "never by a choice" in sets["evaluation"].role
    for claim in registry.claims:
        assert claim.statement and claim.paper and claim.unit and claim.sample
        for cond in claim.conditions:
            assert cond.spec.get("quote" if cond.source == "paper" else "reason").strip()


def test_every_variant_reading_has_its_claim():
    ids = [c.id for c in ARM.claims]
    assert ids[6:] == [f"{v}-fewer-examples" for v in arm_claims.READINGS]
    for v, (base, changes) in arm_claims.READINGS.items():
        words = ", ".join(f"{k}={val}" for k, val in changes.items())
        assert f"'{v}' ({base} with {words};" in ARM.claim(f"{v}-fewer-examples").statement


# -- zhang-arm ---------------------------------------------------------------------------------
def test_the_arm_measurements_judge_every_claim():
    ap = ActiveParams(budget=16, batch=4, max_epochs=15, candidates=8)
    names = ("active", "passive", "pool", "generate", *arm_claims.READINGS)
    runs = {m: [run_method(m, s, params=ap) for s in (0, 1)] for m in names}
    arm = Arm(ArmParams())
    m = arm_claims.measurements(runs, arm, ap)
    claims, missing = judge(ARM, m, reading="as-read")
    assert missing == [] and [c.id for c in claims] == [c.id for c in ARM.claims]
    # what is shown is measured, but the errors at 150 and 250 examples (past this budget)
    # and the methods these runs lack
    absent = ("at_150", "at_250", "as-read", "squared")
    shown = [n for c in ARM.claims for n in c.shows if not any(a in n for a in absent)]
    assert all(n in m for n in shown)
    # the shown p of each interval's fall is the p its condition read
    cont = claims[0].measured
    assert [o["p"] for o in cont["conditions"]] == pytest.approx(
        m["p_falls.hand_error_mm.active"], nan_ok=True
    )
    # a variant reading not run: its claim is not judged, the others are
    del runs["active-config"]
    claims, missing = judge(ARM, arm_claims.measurements(runs, arm, ap), reading="fair")
    assert missing == ["active-config-fewer-examples"] and len(claims) == len(ARM.claims) - 1


def _checkpoints(rows):
    """error_at.hand_error_mm.active.checkpoint1..6 from rows of six errors, one per seed."""
    e = np.array(rows, dtype=np.float64)
    return {f"error_at.hand_error_mm.active.checkpoint{k + 1}": e[:, k] for k in range(6)}


def _arm(**changes):
    """Hand-made measurements under which every arm claim holds (6 seeds)."""
    falling = [[60 - (5 + s) * k for k in range(6)] for s in range(6)]
    m = {
        **_checkpoints(falling),
        "reach.hand_error_mm.passive": [140, 150, 160, 170, 180, 190],
        "reach.hand_error_mm.active": [100, 110, 120, 130, 141, 145],
        "coverage.active": [0.8, 0.9, 0.9, 0.95, 0.9, 1.0],
        "start_distance.passive": [8, 9, 10, 11, 12, 9.5],
        "start_distance.active": [2, 3, 4, 5, 2.5, 3.5],
        "jumps_after_first.active": [0, 1, 1, 2, 3, 1],
        "jump_fraction.active": [0.1, 0.2, 0.6, 0.3, 0.49, 0.7],
        "angle_levels.active": [40, 41, 42, 43, 44, 45],
        "angle_levels.passive": [30, 31, 32, 33, 34, 35],
        "final.hand_error_mm.passive": [35, 38, 40, 40, 41, 50],
        "accepted_share_median.passive": 0.6,
        "reach.hand_error_mm.active-novelty": [150, 160, 170, 180, 190, 200],
        "reach.hand_error_mm.active-config": [10, 20, 30, 40, 50, 60],
    }
    return {**m, **changes}


def test_hand_made_arm_measurements_pass_every_claim():
    got, missing = verdicts(ARM, _arm(), "fair")
    # the rules as they were in code: every interval falls (Wilcoxon p = 1/64 each);
    # passive needs more examples (Mann-Whitney p < 0.05) and active fewer on average;
    # median coverage 0.9 >= 0.9; nearer (p < 0.05), median jumps 1 >= 1, median fraction
    # 0.395 < 0.5; more levels; median 40 mm <= 40 and 0.6 of rounds accepted > 0.5
    assert missing == [] and got == {
        "continuous-improvement": True,
        "fewer-examples": True,
        "xy-coverage": True,
        "local-then-jumps": True,
        "early-angle-variety": True,
        "learner-fits": True,
        "active-novelty-fewer-examples": False,  # it needs more examples than passive
        "active-config-fewer-examples": True,
    }


@pytest.mark.parametrize(
    "claim, changes",
    [
        # one interval with no seed changing: no test possible (p undefined), the claim fails
        ("continuous-improvement", _checkpoints([[60, 55, 55, 45, 40, 35]] * 6)),
        # in one interval one seed rises by more than the five others fall: p about 0.2
        (
            "continuous-improvement",
            _checkpoints([[60, 55, 50, 45, 40, 35]] * 5 + [[60, 55, 80, 45, 40, 35]]),
        ),
        # the rank test passes, but a run that never reaches makes active's mean higher
        ("fewer-examples", {"reach.hand_error_mm.active": [100, 110, 120, 130, 135, 1000]}),
        # active no better than passive
        ("fewer-examples", {"reach.hand_error_mm.active": [140, 150, 160, 170, 180, 190]}),
        ("xy-coverage", {"coverage.active": [0.8, 0.89, 0.89, 0.95, 0.89, 1.0]}),
        ("local-then-jumps", {"start_distance.active": [8, 9, 10, 11, 12, 9.5]}),
        ("local-then-jumps", {"jumps_after_first.active": [0, 0, 0, 2, 3, 1]}),
        ("local-then-jumps", {"jump_fraction.active": [0.5] * 6}),  # half is not under half
        ("early-angle-variety", {"angle_levels.active": [30, 31, 32, 33, 34, 35]}),
        ("learner-fits", {"final.hand_error_mm.passive": [35, 38, 40, 41, 41, 50]}),
        ("learner-fits", {"accepted_share_median.passive": 0.5}),  # half is not most
    ],
)
def test_hand_made_arm_measurements_fail_a_claim(claim, changes):
    before, _ = verdicts(ARM, _arm(), "fair")
    after, _ = verdicts(ARM, _arm(**changes), "fair")
    assert before[claim] and not after[claim]
    assert {k: v for k, v in after.items() if k != claim} == {
        k: v for k, v in before.items() if k != claim
    }


# -- zhang-transport ---------------------------------------------------------------------------
def _transport(seeds=3, pop=20, n_test=4, **changes):
    """collect()'s data, made by hand: every stat of generation 0 worse than the evolved
    best's, every curve rising, Fig. 10-like events in evolved teams only."""
    rng = np.random.default_rng(0)
    col = {k: i for i, k in enumerate(STAT_NAMES)}

    def eps(n, **means):
        out = rng.uniform(0.5, 1.5, size=(n, len(STAT_NAMES)))
        for k, v in means.items():
            out[:, col[k]] *= v
        return out

    bad = {"fitness": 20, "final_distance": 11, "collisions": 16, "out_of_sight": 35, "away": 11}
    good = {"fitness": 60, "final_distance": 7, "collisions": 5, "out_of_sight": 18, "away": 6}
    world = SimpleNamespace(
        away_range=4, s_saturation=1.0, sight_range=10, table_gap=12, start_rows=2
    )
    brain = SimpleNamespace(settle_iterations=4, max_iterations=30)
    problem = SimpleNamespace(world=world, brain=brain)
    config = SimpleNamespace(
        run=SimpleNamespace(population=pop), algorithm=SimpleNamespace(replace_fraction=0.05)
    )
    data = {
        "info": {"variant": "paper"},
        "curves_best": np.array([[50.0 + s, 60, 70 + s] for s in range(seeds)]),
        "curves_mean": np.array([[20.0 + s, 40, 60 + s] for s in range(seeds)]),
        "runs": [(config, problem)] * seeds,
        "col": col,
        "g0_rows": eps(seeds * pop, **bad),
        "fin_rows": eps(seeds * pop, **good),
        "g0_eps": eps(seeds * pop * n_test, **bad, steps_moved=25),
        "best_eps": eps(seeds * 4 * n_test, **good, steps_moved=25),
        "oos0_eps": np.ones(seeds * pop * n_test),
        "oos1_eps": np.ones(seeds * 4 * n_test),
        "traces": [{"iterations": np.array([5, 30, 30])}] * seeds,
        "rnn_periods": np.array([0, 1, 2, 0]),
        "events1": rng.uniform(0.05, 0.2, size=(seeds, n_test)),
        "events0": np.zeros((seeds, n_test)),
    }
    return {**data, **changes}


def test_the_transport_measurements_judge_every_claim():
    m = zt_claims.measurements(_transport())
    claims, missing = judge(ZT, m, reading="paper")
    assert missing == [] and all(c.passed for c in claims)
    ids = ["fitness-rises", "evolved-team-better", "herding", "som-settles"]
    assert [c.id for c in claims] == ids
    assert all(n in m for c in ZT.claims for n in c.shows)
    assert m["offspring"] == 2 * 1 and m["robots_starting_out_of_sight"] == 1.0


@pytest.mark.parametrize(
    "claim, make",
    [
        # one seed's best ends where it began (the strict "rises" of the code): 2 of 3 seeds
        (
            "fitness-rises",
            lambda d: {**d, "curves_best": np.array([[50.0, 60, 70], [55, 55, 55], [52, 60, 72]])},
        ),
        # the average falls on one seed
        (
            "fitness-rises",
            lambda d: {**d, "curves_mean": np.array([[20.0, 40, 60], [50, 40, 30], [22, 40, 62]])},
        ),
        # re-tested, the final population no better than generation 0
        ("fitness-rises", lambda d: {**d, "fin_rows": d["g0_rows"]}),
        # as many collisions after evolution as before
        ("evolved-team-better", lambda d: _same(d, "collisions")),
        ("evolved-team-better", lambda d: _same(d, "out_of_sight")),
        # as many away steps per robot as generation 0, and as many steps moved
        ("herding", lambda d: _same(d, "away")),
        # fewer away steps per robot, but the evolved robots barely move: per step moved the
        # evolved team is not better
        ("herding", lambda d: _scale(d, "steps_moved", 0.2)),
        # no Fig. 10-like event in evolved teams: the code's "rate > 0" fails
        ("som-settles", lambda d: {**d, "events1": np.zeros_like(d["events1"])}),
        # events, but no more often than in generation 0
        ("som-settles", lambda d: {**d, "events0": d["events1"] + 0.1}),
    ],
)
def test_hand_made_transport_measurements_fail_a_claim(claim, make):
    got, missing = verdicts(ZT, zt_claims.measurements(make(_transport())), "paper")
    assert missing == [] and not got[claim]
    assert all(v for k, v in got.items() if k != claim)


def _same(d, key):
    """The evolved best's episodes with generation 0's values of ``key``."""
    best = d["best_eps"].copy()
    best[:, d["col"][key]] = d["g0_eps"][: best.shape[0], d["col"][key]]
    return {**d, "best_eps": best}


def _scale(d, key, f):
    best = d["best_eps"].copy()
    best[:, d["col"][key]] *= f
    return {**d, "best_eps": best}

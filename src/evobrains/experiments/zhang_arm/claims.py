"""The zhang-arm claims, measured from the saved runs: continuous improvement, fewer examples
(bit, angle and hand error side by side), xy coverage, local search with jumps, early variety
of joint angles; the fair test's precondition (the learner fits); one extra claim per variant
reading; and the locality-efficiency trade-off over mutation reaches."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...active import VARIANTS as READINGS  # not "VARIANTS": that name means --variant
from ...active import ActiveParams, ActiveResult
from ...active.analysis import distinct_levels, examples_to_reach, jump_summary, xy_coverage
from ...worlds.arm import Arm
from ..claims import ALPHA, Claim, bootstrap_ci, mann_whitney_greater

__all__ = [
    "METRICS",
    "PRIMARY",
    "COVERAGE_AT",
    "READINGS",
    "cells",
    "angles",
    "check_claims",
    "FIT_BAR_MM",
    "reach_label",
]

REPORT_AT = (150, 250)  # hand error reported at these example counts (and at the budget)
METRICS = {
    "bit_error_rate": "bit error rate",
    "angle_error_deg": "joint-angle error (deg)",
    "hand_error_mm": "hand-position error (mm)",
}
PRIMARY = "hand_error_mm"
COVERAGE_AT = 250  # "using about a quarter (250) of all possible examples"
ALMOST_ALL = 0.9  # "almost all of the training points on this plane are explored"
FIT_BAR_MM = 40.0  # the fair test's bar: passive learning at the budget, hand error (mm)
CHECKPOINTS = 6  # continuous improvement: the error at every budget/6 examples


def _curves(runs: dict[str, list[ActiveResult]], key: str, ns: np.ndarray) -> dict[str, np.ndarray]:
    return {m: np.stack([r.curve(key, ns) for r in rs]) for m, rs in runs.items()}


def cells(r: ActiveResult) -> np.ndarray:
    return np.array([[e["ix"], e["iy"], e["iz"]] for e in r.examples], dtype=np.int64)


def _queries_at(r: ActiveResult, n: float) -> int | None:
    """Teacher queries made by the time the run had trained ``n`` examples (None: never)."""
    if n > r.rounds[-1]["examples"]:
        return None
    return int(next(x["queries"] for x in r.rounds if x["examples"] >= n))


def _reach_test(curves: dict[str, np.ndarray], ns: np.ndarray, budget: int) -> dict[str, Any]:
    """Examples each method needs to reach the error passive learning has at half the budget."""
    half = int(np.searchsorted(ns, budget // 2))
    thr = float(np.median(curves["passive"][:, half]))
    never = float(budget + 1)
    reach = {
        m: [examples_to_reach(ns, c, thr, never=never) for c in cs] for m, cs in curves.items()
    }
    out: dict[str, Any] = {
        "threshold": thr,
        "threshold_rule": f"median passive error at {int(ns[half])} examples",
        "never_value": never,
        "examples_to_reach": reach,
        "mean_examples_to_reach": {m: float(np.mean(v)) for m, v in reach.items()},
        "active_vs_passive": mann_whitney_greater(reach["passive"], reach["active"]),
    }
    if "pool" in reach:
        out["pool_vs_passive"] = mann_whitney_greater(reach["passive"], reach["pool"])
    return out


def reach_label(settings: dict[str, Any]) -> str:
    """'1 cell', 'up to 3 cells' or 'redraw': a run's mutation reach, from its ActiveParams."""
    if settings.get("mutation", "step") == "redraw":
        return "redraw"
    k = int(settings.get("mutation_step", 1))
    return "1 cell" if k == 1 else f"up to {k} cells"


def _wilcoxon_less(a: np.ndarray, b: np.ndarray) -> float:
    """One-sided Wilcoxon signed-rank p for 'a < b' (paired); NaN when no pair differs."""
    from scipy import stats

    d = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
    if d.size < 2 or not np.any(d != 0):
        return float("nan")
    return float(stats.wilcoxon(d, alternative="less").pvalue)


def _continuous(curves: dict[str, np.ndarray], budget: int, caveat: str) -> Claim:
    """Test error falls from each checkpoint (every budget/6 examples) to the next."""
    at = [max(1, round(budget * k / CHECKPOINTS)) for k in range(1, CHECKPOINTS + 1)]
    per: dict[str, Any] = {}
    for k, c in curves.items():
        a = c["active"]
        steps = []
        for n0, n1 in zip(at[:-1], at[1:]):
            e0, e1 = a[:, n0 - 1], a[:, n1 - 1]
            steps.append(
                {
                    "from": n0,
                    "to": n1,
                    "mean_before": float(e0.mean()),
                    "mean_after": float(e1.mean()),
                    "seeds_falling": int(np.sum(e1 < e0)),
                    "p_falls": _wilcoxon_less(e1, e0),
                }
            )
        ps = [st["p_falls"] for st in steps]
        per[k] = {"steps": steps, "holds": bool(all(np.isfinite(p) and p < ALPHA for p in ps))}
    return Claim(
        "continuous-improvement",
        "The learning curves show continuous improvement of generalisation performance "
        "(active learning).",
        {
            "metric": PRIMARY,
            "checkpoints": at,
            "per_metric": per,
            "holds_on": [k for k, v in per.items() if v["holds"]],
        },
        per[PRIMARY]["holds"],
        caveat + f"Error of the active runs on all targets at every {budget // CHECKPOINTS} "
        "examples; holds on a metric if it falls over every interval (one-sided Wilcoxon "
        f"signed-rank over seeds, alpha {ALPHA} each); the verdict is on {PRIMARY}.",
    )


def _fit_claim(
    runs: dict[str, list[ActiveResult]], curves: dict[str, np.ndarray], budget: int, caveat: str
) -> Claim:
    """The fair test's precondition: the learner fits (passive learning at the budget)."""
    hand = curves[PRIMARY]["passive"][:, -1]
    acc = {m: [int(sum(x["accepted"] for x in r.rounds)) for r in rs] for m, rs in runs.items()}
    n_rounds = {m: int(np.mean([len(r.rounds) for r in rs])) for m, rs in runs.items()}
    med = float(np.median(hand))
    return Claim(
        "learner-fits",
        f"(The fair test's precondition, not a claim of the paper.) Passive learning reaches "
        f"<= {FIT_BAR_MM:.0f} mm hand error at {budget} examples, and Fig. 4's acceptance test "
        "ends most rounds.",
        {
            "passive_hand_error_mm": hand.tolist(),
            "passive_median_mm": med,
            "bar_mm": FIT_BAR_MM,
            "accepted_rounds": acc,
            "rounds": n_rounds,
            "accepted_share_median": {
                m: float(np.median(v)) / max(n_rounds[m], 1) for m, v in acc.items()
            },
        },
        bool(med <= FIT_BAR_MM and np.median(acc["passive"]) > n_rounds["passive"] / 2),
        caveat + "Median over seeds; a round is accepted when every output of every training "
        "example is within the tolerance of its target before the epoch cap.",
    )


def _tradeoff(
    runs: dict[str, list[ActiveResult]],
    tests: dict[str, Any],
    meta: dict[str, Any] | None,
    first: int,
) -> list[dict[str, Any]]:
    """One point per mutation reach: distance of the first examples from the start, and the
    examples needed to reach passive learning's error at half the budget, per metric."""
    ms = (meta or {}).get("method_settings", {})
    names = [
        m
        for m in runs
        if ms.get(m, {}).get("method") == "active"
        and not m.startswith("as-read")
        and m not in READINGS
        and ms[m]["active"].get("error_kind") == ms["active"]["active"].get("error_kind")
    ]
    pts = []
    for m in ["passive", *names]:
        d = [jump_summary(cells(r), first=first)["start_distance_first"] for r in runs[m]]
        pts.append(
            {
                "method": m,
                "reach": "passive" if m == "passive" else reach_label(ms[m]["active"]),
                "start_distance_cells": float(np.mean(d)),
                "mean_examples_to_reach": {
                    k: float(np.mean(t["examples_to_reach"][m])) for k, t in tests.items()
                },
                "p_fewer_than_passive": {
                    k: mann_whitney_greater(
                        t["examples_to_reach"]["passive"], t["examples_to_reach"][m]
                    )["p_greater"]
                    for k, t in tests.items()
                },
            }
        )
    return pts


def check_claims(
    runs: dict[str, list[ActiveResult]],
    arm: Arm,
    ap: ActiveParams,
    quick: bool,
    meta: dict[str, Any] | None = None,
) -> tuple[list[Claim], dict[str, Any]]:
    budget = ap.budget
    ns = np.arange(1, budget + 1)
    curves = {k: _curves(runs, k, ns) for k in METRICS}
    few = len(runs["active"]) < 4
    caveat = ""
    if quick:
        caveat = "Quick run: a smoke budget; too few seeds and examples to decide. "
    elif few:
        caveat = "Fewer than 4 seeds: the test cannot decide. "
    rng = np.random.default_rng(0)  # bootstrap resampling only; fixed so reports are stable

    # 1. Fewer examples for a given generalisation error.
    tests = {k: _reach_test(curves[k], ns, budget) for k in METRICS}
    prim = tests[PRIMARY]
    reach_a = prim["examples_to_reach"]["active"]
    auc = {m: c.mean(axis=1) for m, c in curves[PRIMARY].items()}

    def fewer(t: dict[str, Any], m: str = "active") -> bool:
        p = mann_whitney_greater(t["examples_to_reach"]["passive"], t["examples_to_reach"][m])
        mean = t["mean_examples_to_reach"]
        return bool(p["p_greater"] < ALPHA and mean[m] < mean["passive"])

    holds_on = {k: fewer(t) for k, t in tests.items()}
    passed1 = holds_on[PRIMARY]
    c1 = Claim(
        "fewer-examples",
        "Active learning reaches a given generalisation error with fewer examples than passive "
        "learning.",
        {
            "metric": PRIMARY,
            "holds_on": holds_on,
            **prim,
            "active_queries_at_reach": [_queries_at(r, n) for r, n in zip(runs["active"], reach_a)],
            "mean_error_over_budget": {m: float(v.mean()) for m, v in auc.items()},
            "mean_error_active_minus_passive_ci": bootstrap_ci(
                auc["active"], rng, other=auc["passive"]
            ),
            "final": {
                k: {m: float(np.mean(c[:, -1])) for m, c in curves[k].items()} for k in METRICS
            },
            "mean_error_at": {
                str(n): {m: float(np.mean(c[:, n - 1])) for m, c in curves[PRIMARY].items()}
                for n in (*[a for a in REPORT_AT if a < budget], budget)
            },
            "mean_queries": {m: float(np.mean([r.queries for r in rs])) for m, rs in runs.items()},
            "other_metrics": {
                k: {
                    "threshold": t["threshold"],
                    "mean_examples_to_reach": t["mean_examples_to_reach"],
                    "p_active_fewer": t["active_vs_passive"]["p_greater"],
                    "active_queries_at_reach": [
                        _queries_at(r, n)
                        for r, n in zip(runs["active"], t["examples_to_reach"]["active"])
                    ],
                }
                for k, t in tests.items()
                if k != PRIMARY
            },
        },
        passed1,
        caveat + f"At equal examples: one-sided Mann-Whitney U over seeds (passive > active), "
        f"alpha {ALPHA}, on each of bit, angle and hand error (holds_on); the verdict is on "
        f"{PRIMARY}. A run that never reaches the threshold counts as {budget + 1} examples; "
        "teacher queries are counted separately (active_queries_at_reach, mean_queries).",
    )

    # 2. With ~250 examples the explored points cover almost all of the xy plane.
    n_cov = min(COVERAGE_AT, budget)
    g = arm.p.grid_n
    cov = {m: [xy_coverage(cells(r), g, n_cov) for r in rs] for m, rs in runs.items()}
    qcov = []
    for r in runs["active"]:
        q = _queries_at(r, n_cov) or 0
        qcells = arm.grid_indices()[np.array(r.query_order[:q], dtype=np.int64)]
        qcov.append(xy_coverage(qcells, g))
    med = float(np.median(cov["active"]))
    c2 = Claim(
        "xy-coverage",
        f"With about {COVERAGE_AT} examples (a quarter of the space) the explored points cover "
        "almost all of the xy plane.",
        {
            "examples": n_cov,
            "threshold": ALMOST_ALL,
            "active_training_coverage": cov["active"],
            "active_median": med,
            "active_queried_coverage": qcov,
            "mean_coverage": {m: float(np.mean(v)) for m, v in cov.items()},
        },
        bool(med >= ALMOST_ALL),
        caveat + f"Coverage = share of the {g * g} xy columns holding a training example "
        f"among the first {n_cov}; 'almost all' read as >= {ALMOST_ALL:.0%} (median over seeds).",
    )

    # 3. The search starts near its first example and later jumps to distant regions.
    first = max(5, budget // 25)
    js = {m: [jump_summary(cells(r), first=first) for r in runs[m]] for m in ("active", "passive")}
    start_a = [j["start_distance_first"] for j in js["active"]]
    start_p = [j["start_distance_first"] for j in js["passive"]]
    near = mann_whitney_greater(start_p, start_a)
    later = float(np.median([j["jumps_after_first"] for j in js["active"]]))
    frac = float(np.median([j["jump_fraction"] for j in js["active"]]))
    passed3 = bool(near["p_greater"] < ALPHA and later >= 1 and frac < 0.5)
    c3 = Claim(
        "local-then-jumps",
        "The search starts in the vicinity of its first example and sometimes jumps to distant "
        "regions.",
        {
            "first_examples": first,
            "start_distance_cells": {"active": start_a, "passive": start_p},
            "nearer_than_passive": near,
            "active_jumps_after_first_median": later,
            "active_jump_fraction_median": frac,
            "per_seed": js,
        },
        passed3,
        caveat + f"Near: mean distance (grid cells) of examples 2..{first + 1} from the first, "
        "active < passive (Mann-Whitney). Jump: an example >= 2 cells (Chebyshev) from every "
        "earlier one; holds if the median run jumps at least once after those first examples "
        "and under half of its examples are jumps ('sometimes').",
    )

    # 4. Many joint-angle combinations are used already in early generations.
    early = max(5, budget // 5)
    lv = {
        m: [distinct_levels(arm.quantise(angles(arm, r)[:early])) for r in runs[m]]
        for m in ("active", "passive")
    }
    t4 = mann_whitney_greater(lv["active"], lv["passive"])
    c4 = Claim(
        "early-angle-variety",
        "Many joint-angle combinations are used already in early generations (configuration "
        "space).",
        {"early_examples": early, "distinct_levels_per_joint": lv, "test": t4},
        bool(t4["p_greater"] < ALPHA),
        caveat + f"Distinct {2**arm.p.angle_bits}-level values per joint among the first "
        f"{early} examples, averaged over the 4 joints; active > passive (Mann-Whitney).",
    )
    extra = _variant_claims(runs, tests, caveat, budget)
    c0 = _continuous(curves, budget, caveat)
    fit = _fit_claim(runs, curves, budget, caveat)
    trade = _tradeoff(runs, tests, meta, first)
    measured = {
        "curves": curves,
        "ns": ns,
        "coverage": cov,
        "jumps": js,
        "tradeoff": trade,
        "tests": tests,
    }
    return [c0, c1, c2, c3, c4, fit, *extra], measured


def angles(arm: Arm, r: ActiveResult) -> np.ndarray:
    return arm.inverse_kinematics(arm.positions(cells(r)))


def _variant_claims(
    runs: dict[str, list[ActiveResult]], tests: dict[str, Any], caveat: str, budget: int
) -> list[Claim]:
    """One extra claim per variant run: the fewer-examples test under that reading."""
    prim = tests[PRIMARY]
    out = []
    for v in READINGS:
        if v not in runs:
            continue
        reach = prim["examples_to_reach"]
        t = mann_whitney_greater(reach["passive"], reach[v])
        base, changes = READINGS[v]
        opts = ", ".join(f"{k}={val}" for k, val in changes.items())
        out.append(
            Claim(
                f"{v}-fewer-examples",
                f"Extra reading '{v}' ({base} with {opts}; not the paper's method as read "
                "by default): it reaches the error passive learning has at half the budget "
                "with fewer examples than passive learning.",
                {
                    "metric": PRIMARY,
                    "threshold": prim["threshold"],
                    "examples_to_reach": {m: reach[m] for m in (v, "passive", "active")},
                    "mean_examples_to_reach": {
                        m: prim["mean_examples_to_reach"][m] for m in (v, "passive", "active")
                    },
                    "vs_passive": t,
                    "queries_at_reach": [_queries_at(r, n) for r, n in zip(runs[v], reach[v])],
                    "mean_queries": {
                        m: float(np.mean([r.queries for r in runs[m]]))
                        for m in (v, "passive", "active")
                    },
                },
                bool(t["p_greater"] < ALPHA and np.mean(reach[v]) < np.mean(reach["passive"])),
                caveat + f"As fewer-examples, for this reading: one-sided Mann-Whitney U "
                f"(passive > {v}), alpha {ALPHA}; never = {budget + 1}. Teacher queries are "
                "counted separately (see measured).",
            )
        )
    return out


# -- the report --------------------------------------------------------------------------------

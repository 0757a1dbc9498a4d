"""The zhang-arm claims, measured from the saved runs: continuous improvement, fewer examples
(bit, angle and hand error side by side), xy coverage, local search with jumps, early variety
of joint angles; the fair test's precondition (the learner fits); one extra claim per variant
reading; and the locality-efficiency trade-off over mutation reaches.

:func:`measurements` names every number the claims read; the registry (``claims.toml``) holds
the rules, and :func:`check_claims` is the generic evaluator's verdict on them
(:mod:`evobrains.experiments.verdicts`). :func:`analyse` keeps the figures' data.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ...active import VARIANTS as READINGS  # not "VARIANTS": that name means --variant
from ...active import ActiveParams, ActiveResult
from ...active.analysis import distinct_levels, examples_to_reach, jump_summary, xy_coverage
from ...worlds.arm import Arm
from ..claims import Claim, mann_whitney_greater
from ..verdicts import judge, load_registry

__all__ = [
    "METRICS",
    "PRIMARY",
    "COVERAGE_AT",
    "READINGS",
    "REGISTRY",
    "cells",
    "angles",
    "analyse",
    "measurements",
    "check_claims",
    "reach_label",
]

REGISTRY = load_registry(Path(__file__).with_name("claims.toml"))
REPORT_AT = (150, 250)  # hand error reported at these example counts (and at the budget)
METRICS = {
    "bit_error_rate": "bit error rate",
    "angle_error_deg": "joint-angle error (deg)",
    "hand_error_mm": "hand-position error (mm)",
}
PRIMARY = "hand_error_mm"
COVERAGE_AT = 250  # "using about a quarter (250) of all possible examples"
CHECKPOINTS = 6  # continuous improvement: the error at every budget/6 examples


def _curves(runs: dict[str, list[ActiveResult]], key: str, ns: np.ndarray) -> dict[str, np.ndarray]:
    return {m: np.stack([r.curve(key, ns) for r in rs]) for m, rs in runs.items()}


def cells(r: ActiveResult) -> np.ndarray:
    return np.array([[e["ix"], e["iy"], e["iz"]] for e in r.examples], dtype=np.int64)


def angles(arm: Arm, r: ActiveResult) -> np.ndarray:
    return arm.inverse_kinematics(arm.positions(cells(r)))


def _queries_at(r: ActiveResult, n: float) -> float:
    """Teacher queries made by the time the run had trained ``n`` examples (NaN: never)."""
    if n > r.rounds[-1]["examples"]:
        return float("nan")
    return float(next(x["queries"] for x in r.rounds if x["examples"] >= n))


def _reach_test(curves: dict[str, np.ndarray], ns: np.ndarray, budget: int) -> dict[str, Any]:
    """Examples each method needs to reach the error passive learning has at half the budget."""
    half = int(np.searchsorted(ns, budget // 2))
    thr = float(np.median(curves["passive"][:, half]))
    never = float(budget + 1)
    reach = {
        m: [examples_to_reach(ns, c, thr, never=never) for c in cs] for m, cs in curves.items()
    }
    return {
        "threshold": thr,
        "threshold_rule": f"median passive error at {int(ns[half])} examples",
        "never_value": never,
        "examples_to_reach": reach,
        "mean_examples_to_reach": {m: float(np.mean(v)) for m, v in reach.items()},
    }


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


def analyse(
    runs: dict[str, list[ActiveResult]], arm: Arm, ap: ActiveParams, meta: dict[str, Any] | None
) -> dict[str, Any]:
    """The figures' data: curves on the examples axis, the reach tests per metric, coverage,
    jumps and the locality-efficiency trade-off."""
    budget = ap.budget
    ns = np.arange(1, budget + 1)
    curves = {k: _curves(runs, k, ns) for k in METRICS}
    tests = {k: _reach_test(curves[k], ns, budget) for k in METRICS}
    n_cov, g = min(COVERAGE_AT, budget), arm.p.grid_n
    first = max(5, budget // 25)
    return {
        "curves": curves,
        "ns": ns,
        "coverage": {m: [xy_coverage(cells(r), g, n_cov) for r in rs] for m, rs in runs.items()},
        "jumps": {
            m: [jump_summary(cells(r), first=first) for r in runs[m]] for m in ("active", "passive")
        },
        "tradeoff": _tradeoff(runs, tests, meta, first),
        "tests": tests,
        "first_examples": first,
        "coverage_examples": n_cov,
    }


def _continuous(curves: dict[str, dict[str, np.ndarray]], budget: int) -> dict[str, Any]:
    """The active runs' error at every budget/6 examples, and the one-sided Wilcoxon p of a
    fall over each interval (shown beside the verdict)."""
    at = [max(1, round(budget * k / CHECKPOINTS)) for k in range(1, CHECKPOINTS + 1)]
    out: dict[str, Any] = {"checkpoints": at}
    for k, c in curves.items():
        a = c["active"]
        for i, n in enumerate(at, start=1):
            out[f"error_at.{k}.active.checkpoint{i}"] = a[:, n - 1]
        out[f"p_falls.{k}.active"] = [
            _wilcoxon_less(a[:, n1 - 1], a[:, n0 - 1]) for n0, n1 in zip(at[:-1], at[1:])
        ]
    return out


def _fewer(runs: dict[str, list[ActiveResult]], an: dict[str, Any], budget: int) -> dict[str, Any]:
    """Examples to reach passive's error at half the budget, per metric and method; queries
    at that point; errors at the budget and at the report points."""
    out: dict[str, Any] = {}
    for k, t in an["tests"].items():
        reach = t["examples_to_reach"]
        out[f"reach_threshold.{k}"] = t["threshold"]
        for m, rs in runs.items():
            out[f"reach.{k}.{m}"] = reach[m]
            out[f"p_fewer.{k}.{m}"] = mann_whitney_greater(reach["passive"], reach[m])["p_greater"]
            out[f"queries_at_reach.{k}.{m}"] = [_queries_at(r, n) for r, n in zip(rs, reach[m])]
            out[f"final.{k}.{m}"] = an["curves"][k][m][:, -1]
    for m, c in an["curves"][PRIMARY].items():
        out[f"mean_error_over_budget.{PRIMARY}.{m}"] = c.mean(axis=1)
        for n in (n for n in REPORT_AT if n < budget):
            out[f"mean_error_at_{n}.{PRIMARY}.{m}"] = float(np.mean(c[:, n - 1]))
    for m, rs in runs.items():
        out[f"mean_queries.{m}"] = float(np.mean([r.queries for r in rs]))
    return out


def _coverage(runs: dict[str, list[ActiveResult]], arm: Arm, an: dict[str, Any]) -> dict:
    """Share of the xy columns holding one of the first examples, and the same for the
    targets the teacher was asked about by then."""
    n_cov = an["coverage_examples"]
    out: dict[str, Any] = {f"coverage.{m}": v for m, v in an["coverage"].items()}
    qcov = []
    for r in runs["active"]:
        q = int(np.nan_to_num(_queries_at(r, n_cov)))
        qcells = arm.grid_indices()[np.array(r.query_order[:q], dtype=np.int64)]
        qcov.append(xy_coverage(qcells, arm.p.grid_n))
    return {**out, "queried_coverage.active": qcov, "coverage_examples": n_cov}


def _locality(runs: dict[str, list[ActiveResult]], arm: Arm, an: dict[str, Any], budget: int):
    """Distance of the first examples from the start, jumps, and angle levels used early."""
    js = an["jumps"]
    early = max(5, budget // 5)
    out: dict[str, Any] = {"first_examples": an["first_examples"], "early_examples": early}
    for m in ("active", "passive"):
        out[f"start_distance.{m}"] = [j["start_distance_first"] for j in js[m]]
        out[f"angle_levels.{m}"] = [
            distinct_levels(arm.quantise(angles(arm, r)[:early])) for r in runs[m]
        ]
    for key in ("jumps", "jumps_after_first", "jump_fraction"):
        out[f"{key}.active"] = [j[key] for j in js["active"]]
    return out


def _fit(runs: dict[str, list[ActiveResult]]) -> dict[str, Any]:
    """Per method, the median count of rounds ended by the acceptance test over the mean
    count of rounds (the fair test's precondition reads passive learning's)."""
    out: dict[str, Any] = {}
    for m, rs in runs.items():
        acc = [int(sum(x["accepted"] for x in r.rounds)) for r in rs]
        n_rounds = int(np.mean([len(r.rounds) for r in rs]))
        out[f"rounds.{m}"] = n_rounds
        out[f"accepted_share_median.{m}"] = float(np.median(acc)) / max(n_rounds, 1)
    return out


def measurements(
    runs: dict[str, list[ActiveResult]],
    arm: Arm,
    ap: ActiveParams,
    meta: dict[str, Any] | None = None,
    analysis: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Every named measurement the registry's claims read (names: ``claims.toml``)."""
    an = analysis or analyse(runs, arm, ap, meta)
    return {
        **_continuous(an["curves"], ap.budget),
        **_fewer(runs, an, ap.budget),
        **_coverage(runs, arm, an),
        **_locality(runs, arm, an, ap.budget),
        **_fit(runs),
    }


def check_claims(
    runs: dict[str, list[ActiveResult]],
    arm: Arm,
    ap: ActiveParams,
    quick: bool,
    meta: dict[str, Any] | None = None,
) -> tuple[list[Claim], dict[str, Any]]:
    """The registry's verdicts on :func:`measurements` (a variant reading's claim only when
    it was run), and the figures' data (:func:`analyse`)."""
    an = analyse(runs, arm, ap, meta)
    reading = (meta or {}).get("variant", "as-read")
    claims, an["not_measured"] = judge(
        REGISTRY, measurements(runs, arm, ap, meta, an), reading=reading
    )
    caveat = ""
    if quick:
        caveat = "Quick run: a smoke budget; too few seeds and examples to decide. "
    elif len(runs["active"]) < 4:
        caveat = "Fewer than 4 seeds: the test cannot decide. "
    return [replace(c, note=caveat + c.note) for c in claims], an

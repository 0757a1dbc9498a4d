"""Reproduce Zhang et al., sec. 2: the robot arm that generates its own training examples.

``evobrains reproduce zhang-arm [--seeds N] [--out DIR] [--quick]`` runs, for every seed, the
active learning loop of Fig. 4 and three baselines under the same training schedule
(:mod:`evobrains.active.loop`): ``active`` (GA creation + critical selection), ``generate``
(GA creation, random choice), ``pool`` (critical selection from the 1000 known targets) and
``passive`` (random grid points), and two other readings of the paper's method as named
variants (:data:`evobrains.active.VARIANTS`): ``active-novelty`` (a GA of several generations
whose fitness is the distance from the training inputs) and ``active-config`` (keep the
candidates whose joint angles the training set lacks). It then measures the paper's claims
(plus one labelled extra claim per variant), draws the learning curves, the Fig. 5 exploration
map and the configuration-space view, and writes ``claims.json`` and a self-contained
``report.html``. ``evobrains report DIR`` rebuilds figures, claims and report from the saved
runs (:func:`build_report`). Walk-through: docs/zhang-arm.md.
"""

from __future__ import annotations

import csv
import io
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..active.analysis import (
    distinct_levels,
    examples_to_reach,
    jump_summary,
    xy_coverage,
)
from ..active.loop import METHODS, ActiveParams, ActiveResult, run_method
from ..active.loop import VARIANTS as READINGS  # not "VARIANTS": that name means --variant
from ..brains.mlp import MLPParams
from ..params import ConfigError
from ..runs.atomic import atomic_write_json, atomic_write_text
from ..worlds.arm import Arm, ArmParams
from .claims import Claim, bootstrap_ci, mann_whitney_greater, write_claims

__all__ = ["reproduce", "build_report", "settings", "DEFAULT_SEEDS", "QUICK_SEEDS"]

PAPER = "zhang-arm"
DEFAULT_SEEDS = 8
QUICK_SEEDS = 4
RUN_METHODS = ("active", "passive", "pool", "generate", *READINGS)
COLORS = {
    "active": "C3",
    "passive": "C0",
    "pool": "C2",
    "generate": "C1",
    "active-novelty": "C4",
    "active-config": "C5",
}
REPORT_AT = (150, 250)  # hand error reported at these example counts (and at the budget)
METRICS = {
    "bit_error_rate": "bit error rate",
    "angle_error_deg": "joint-angle error (deg)",
    "hand_error_mm": "hand-position error (mm)",
}
PRIMARY = "hand_error_mm"
ALPHA = 0.05  # one-sided significance level of every comparison across seeds
COVERAGE_AT = 250  # "using about a quarter (250) of all possible examples"
ALMOST_ALL = 0.9  # "almost all of the training points on this plane are explored"


def settings(quick: bool) -> dict[str, dict[str, Any]]:
    """The arm, loop and network params of a reproduction (quick: a small smoke budget)."""
    active = ActiveParams(budget=100, max_epochs=150) if quick else ActiveParams(budget=300)
    return {"arm": ArmParams().to_dict(), "active": active.to_dict(), "mlp": MLPParams().to_dict()}


# -- running -----------------------------------------------------------------------------------
def _csv(rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    return buf.getvalue()


def _save_run(run_dir: Path, res: ActiveResult) -> None:
    run_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(run_dir / "rounds.csv", _csv(res.rounds))
    atomic_write_text(run_dir / "examples.csv", _csv(res.examples))
    atomic_write_json(
        run_dir / "run.json",
        {
            "summary": res.summary(),
            "rounds": res.rounds,
            "examples": res.examples,
            "query_order": res.query_order,
        },
    )


def _load_run(run_dir: Path) -> ActiveResult:
    d = json.loads((run_dir / "run.json").read_text(encoding="utf-8"))
    s = d["summary"]
    return ActiveResult(
        method=s["method"],
        seed=int(s["seed"]),
        rounds=d["rounds"],
        examples=d["examples"],
        queries=int(s["queries"]),
        teacher_calls=int(s["teacher_calls"]),
        wall_s=float(s["wall_s"]),
        query_order=d["query_order"],
    )


def reproduce(
    out_dir: Path,
    *,
    seeds: int,
    seed_base: int,
    quick: bool,
    backend: str = "local",
    progress: bool = True,
) -> list[Claim]:
    """Run every method for ``seeds`` seeds from ``seed_base``; measure and report the claims."""
    if backend != "local":
        raise ConfigError(
            f"--backend: got {backend!r}; allowed: 'local' for zhang-arm (a run takes seconds)"
        )
    from ..runs.progress import Progress

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cfg = settings(quick)
    arm = Arm(ArmParams.from_dict(cfg["arm"], prefix="arm."))
    ap = ActiveParams.from_dict(cfg["active"], prefix="active.")
    mp = MLPParams.from_dict(cfg["mlp"], prefix="mlp.")
    seed_list = [seed_base + i for i in range(seeds)]
    t0 = time.perf_counter()
    jobs = [(m, s) for s in seed_list for m in RUN_METHODS]
    with Progress(len(jobs), PAPER, mode="auto" if progress else "quiet") as bar:
        for method, seed in jobs:
            res = run_method(method, seed, arm=arm, params=ap, mlp=mp)
            _save_run(out_dir / "runs" / f"{method}-seed{seed}", res)
            bar.update(1, method=method, seed=seed, hand_mm=res.rounds[-1][PRIMARY])
    meta = {
        "paper": PAPER,
        "quick": quick,
        "seeds": seed_list,
        "methods": list(RUN_METHODS),
        "settings": cfg,
        "run_wall_s": time.perf_counter() - t0,
        "started": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
    }
    atomic_write_json(out_dir / "reproduce.json", meta)
    claims, _ = _analyse(out_dir, meta)
    return claims


def build_report(out_dir: str | Path) -> Path:
    """Rebuild figures, ``claims.json`` and ``report.html`` from a reproduction's saved runs."""
    out_dir = Path(out_dir)
    meta = json.loads((out_dir / "reproduce.json").read_text(encoding="utf-8"))
    return _analyse(out_dir, meta)[1]


# -- measuring ---------------------------------------------------------------------------------
def _load_all(out_dir: Path, meta: dict[str, Any]) -> dict[str, list[ActiveResult]]:
    return {
        m: [_load_run(out_dir / "runs" / f"{m}-seed{s}") for s in meta["seeds"]]
        for m in meta["methods"]
    }


def _curves(runs: dict[str, list[ActiveResult]], key: str, ns: np.ndarray) -> dict[str, np.ndarray]:
    return {m: np.stack([r.curve(key, ns) for r in rs]) for m, rs in runs.items()}


def _cells(r: ActiveResult) -> np.ndarray:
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


def _claims(
    runs: dict[str, list[ActiveResult]], arm: Arm, ap: ActiveParams, quick: bool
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
    p1 = prim["active_vs_passive"]["p_greater"]
    passed1 = bool(p1 < ALPHA and np.mean(reach_a) < np.mean(prim["examples_to_reach"]["passive"]))
    c1 = Claim(
        "fewer-examples",
        "Active learning reaches a given generalisation error with fewer examples than passive "
        "learning.",
        {
            "metric": PRIMARY,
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
                }
                for k, t in tests.items()
                if k != PRIMARY
            },
        },
        passed1,
        caveat + f"One-sided Mann-Whitney U over seeds (passive > active), alpha {ALPHA}; "
        f"a run that never reaches the threshold counts as {budget + 1} examples.",
    )

    # 2. With ~250 examples the explored points cover almost all of the xy plane.
    n_cov = min(COVERAGE_AT, budget)
    g = arm.p.grid_n
    cov = {m: [xy_coverage(_cells(r), g, n_cov) for r in rs] for m, rs in runs.items()}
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
    js = {m: [jump_summary(_cells(r), first=first) for r in runs[m]] for m in ("active", "passive")}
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
        m: [distinct_levels(arm.quantise(_angles(arm, r)[:early])) for r in runs[m]]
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
    return [c1, c2, c3, c4, *extra], {"curves": curves, "ns": ns, "coverage": cov, "jumps": js}


def _angles(arm: Arm, r: ActiveResult) -> np.ndarray:
    return arm.inverse_kinematics(arm.positions(_cells(r)))


def _describe(meth: str) -> str:
    if meth in READINGS:
        base, changes = READINGS[meth]
        return ", ".join(METHODS[base]) + "; " + ", ".join(f"{k}={v}" for k, v in changes.items())
    return ", ".join(METHODS.get(meth, ("?",)))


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
def _analyse(out_dir: Path, meta: dict[str, Any]) -> tuple[list[Claim], Path]:
    from ..report import save_figure, write_html_report
    from .zhang_arm_figures import (
        _fig_config_space,
        _fig_exploration,
        _fig_generalisation,
        _fig_locality,
    )

    cfg = meta["settings"]
    arm = Arm(ArmParams.from_dict(cfg["arm"], prefix="arm."))
    ap = ActiveParams.from_dict(cfg["active"], prefix="active.")
    runs = _load_all(out_dir, meta)
    claims, m = _claims(runs, arm, ap, meta["quick"])
    write_claims(out_dir / "claims.json", claims)

    rows = []
    for rs in runs.values():
        for r in rs:
            s = r.summary()
            s["xy_coverage"] = xy_coverage(_cells(r), arm.p.grid_n, min(COVERAGE_AT, ap.budget))
            rows.append(s)
    atomic_write_text(out_dir / "results.csv", _csv(rows))
    atomic_write_json(out_dir / "results.json", rows)
    table = []
    for meth in runs:
        sel = [r for r in rows if r["method"] == meth]
        table.append(
            {
                "method": meth,
                "source, criterion": _describe(meth),
                "examples": int(np.mean([r["examples"] for r in sel])),
                "teacher queries": f"{np.mean([r['queries'] for r in sel]):.0f}",
                **{
                    METRICS[k]: f"{np.mean([r[k] for r in sel]):.3g} ± "
                    f"{np.std([r[k] for r in sel]):.2g}"
                    for k in METRICS
                },
                f"xy coverage @{min(COVERAGE_AT, ap.budget)}": (
                    f"{np.mean([r['xy_coverage'] for r in sel]):.0%}"
                ),
                "run s": f"{np.mean([r['wall_s'] for r in sel]):.2f}",
            }
        )

    fig_dir = out_dir / "figures"
    figs = {
        "generalisation": save_figure(_fig_generalisation(runs, m, arm), fig_dir, "generalisation"),
        "exploration": save_figure(_fig_exploration(runs, arm, ap.budget), fig_dir, "exploration"),
        "config_space": save_figure(
            _fig_config_space(runs, arm, ap.budget), fig_dir, "config_space"
        ),
        "locality": save_figure(_fig_locality(runs, arm), fig_dir, "locality"),
    }
    held = sum(c.passed for c in claims)
    floor = arm.code_resolution()
    blocks: list[tuple] = [
        (
            "text",
            f"Zhang et al., sec. 2: an arm learns inverse kinematics with a 30-"
            f"{cfg['mlp']['hidden']}-24 sigmoid MLP, creating its own training inputs with a GA "
            f"and a simulated teacher. {len(meta['seeds'])} seeds x {len(runs)} methods, "
            f"{ap.budget} examples each, {ap.batch} per round, <= {ap.max_epochs} epochs per "
            f"round. Runs took {meta['run_wall_s']:.1f} s in all"
            + (" (quick: a smoke budget, not a study)." if meta["quick"] else ".")
            + f"\n\n{held} of {len(claims)} claims hold.",
        ),
        ("heading", "Claims"),
        ("claims", claims),
        ("heading", "Results per method (mean ± sd over seeds, at the end of the budget)"),
        ("table", table),
        ("heading", "Generalisation"),
        (
            "figure",
            figs["generalisation"]["png"],
            "Errors on all targets against training examples (mean; band: 10-90 % of seeds) "
            f"and against teacher queries. The code floor is what 6-bit angles alone leave: "
            f"{floor['angle_error_deg']:.2f} deg, {floor['hand_error_mm']:.2f} mm.",
        ),
        ("heading", "Exploration of the workspace (Fig. 5)"),
        (
            "figure",
            figs["exploration"]["png"],
            "xy projection of the workspace for the first seed: each column shaded by the "
            "number of the first training example in it (darker = earlier); x = never; "
            "circle = the first example.",
        ),
        ("heading", "Configuration space"),
        (
            "figure",
            figs["config_space"]["png"],
            "Joint angles of the training examples, coloured by arrival (first seed); "
            "grey: all targets.",
        ),
        ("heading", "Locality and jumps"),
        ("figure", figs["locality"]["png"], "Distance of each new example (all seeds)."),
        ("heading", "Configuration"),
        ("config", cfg),
    ]
    path = write_html_report(
        out_dir / "report.html",
        "Zhang et al. sec. 2: active learning robot arm",
        blocks,
        meta={"seeds": meta["seeds"], "run time (s)": f"{meta['run_wall_s']:.1f}"},
    )
    return claims, path

"""The figures and the report page of the zhang-arm reproduction: learning curves, Fig. 5,
configuration space, locality."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ...active import METHODS, ActiveParams, ActiveResult
from ...active.analysis import xy_coverage
from ...report import save_figure, write_html_report
from ...report.arm import plot_first_arrival, plot_joint_pair
from ...report.figures import plt
from ...worlds.arm import Arm
from ..claims import Claim
from .claims import COVERAGE_AT, METRICS, PRIMARY, READINGS, angles, cells

__all__ = ["COLORS", "write_report"]

COLORS = {
    "active": "C3",
    "passive": "C0",
    "pool": "C2",
    "generate": "C1",
    "active-novelty": "C4",
    "active-config": "C5",
    "active-squared": "C9",
    "reach-1": "C6",
    "reach-3": "C8",
    "as-read-active": "C3",
    "as-read-passive": "C0",
}
DASHED = ("as-read-active", "as-read-passive")  # the settings as first read, beside the fair test


def _color(meth: str) -> str:
    return COLORS.get(meth, "C7")


def _band(ax: Any, x: np.ndarray, c: np.ndarray, label: str, color: str) -> None:
    mean = np.nanmean(c, axis=0)
    ls = "--" if label in DASHED else "-"
    ax.plot(x, mean, color=color, label=label, lw=1.6, ls=ls)
    if label in DASHED:
        return
    if c.shape[0] > 1:
        lo, hi = np.nanquantile(c, [0.1, 0.9], axis=0)
        ax.fill_between(x, lo, hi, color=color, alpha=0.18, lw=0)


def fig_generalisation(runs: dict[str, list[ActiveResult]], m: dict[str, Any], arm: Arm) -> Any:
    floor = arm.code_resolution()
    fig, axes = plt.subplots(1, 4, figsize=(17, 3.8))
    for ax, (k, label) in zip(axes[:3], METRICS.items()):
        for meth, c in m["curves"][k].items():
            _band(ax, m["ns"], c, meth, _color(meth))
        if k == "angle_error_deg":
            ax.axhline(floor["angle_error_deg"], color="k", ls=":", lw=1, label="code floor")
        if k == "hand_error_mm":
            ax.axhline(floor["hand_error_mm"], color="k", ls=":", lw=1, label="code floor")
        ax.set_xlabel("training examples")
        ax.set_ylabel(label)
        ax.set_title(f"{label} on all {arm.n_targets} targets", fontsize=9)
    axes[0].legend(fontsize=8)
    ax = axes[3]
    for meth, rs in runs.items():
        for i, r in enumerate(rs):
            q = [x["queries"] for x in r.rounds]
            e = [x[PRIMARY] for x in r.rounds]
            ls = "--" if meth in DASHED else "-"
            ax.plot(
                q, e, color=_color(meth), alpha=0.5, lw=1, ls=ls, label=meth if i == 0 else None
            )
    ax.set_xscale("log")
    ax.set_xlabel("teacher queries (distinct targets labelled)")
    ax.set_ylabel(METRICS[PRIMARY])
    ax.set_title("the same, against teacher queries (one line per seed)", fontsize=9)
    fig.tight_layout()
    return fig


def fig_exploration(runs: dict[str, list[ActiveResult]], arm: Arm, budget: int) -> Any:
    g = arm.p.grid_n
    shown = [
        m
        for m in ("active", "passive", "reach-1", "generate", "as-read-active", *READINGS)
        if m in runs
    ]
    fig, axes = plt.subplots(1, len(shown), figsize=(4.2 * len(shown), 4.0), layout="constrained")
    axes = np.atleast_1d(axes)
    im = None
    for ax, meth in zip(axes, shown):
        r = runs[meth][0]
        im = plot_first_arrival(ax, arm, cells(r), vmax=1.15 * budget)
        cov = xy_coverage(cells(r), g, min(COVERAGE_AT, budget))
        ax.set_title(f"{meth}, seed {r.seed}: {cov:.0%} of columns", fontsize=9)
    fig.colorbar(im, ax=axes.tolist(), label="example number of first arrival (x: never)")
    return fig


def fig_config_space(runs: dict[str, list[ActiveResult]], arm: Arm, budget: int) -> Any:
    pairs = [(1, 2), (2, 3), (0, 1)]
    shown = [m for m in ("active", "passive", "active-config") if m in runs]
    fig, axes = plt.subplots(
        len(shown), 3, figsize=(13, 3.9 * len(shown)), squeeze=False, layout="constrained"
    )
    everything = arm.inverse_kinematics(arm.positions(arm.grid_indices()))
    sc = None
    for row, meth in zip(axes, shown):
        r = runs[meth][0]
        ang = angles(arm, r)
        for ax, (a, b) in zip(row, pairs):
            sc = plot_joint_pair(ax, everything, ang, a, b, vmax=budget)
            ax.set_title(f"{meth}, seed {r.seed}", fontsize=9)
    fig.colorbar(sc, ax=axes.ravel().tolist(), label="example number (grey: all 1000 targets)")
    return fig


def fig_locality(runs: dict[str, list[ActiveResult]], arm: Arm) -> Any:
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
    for meth in ("active", "passive", "generate", *READINGS):
        if meth not in runs:
            continue
        for i, r in enumerate(runs[meth]):
            c = cells(r)
            d0 = np.linalg.norm(c - c[0], axis=1) * arm.p.grid_step
            dn = np.array([e["nearest_mm"] for e in r.examples])
            kw = {"color": _color(meth), "alpha": 0.45, "lw": 0.9}
            axes[0].plot(d0, label=meth if i == 0 else None, **kw)
            axes[1].plot(dn, label=meth if i == 0 else None, **kw)
    axes[0].set_ylabel("distance from the first example (mm)")
    axes[1].set_ylabel("distance to the nearest earlier example (mm)")
    axes[1].axhline(2 * arm.p.grid_step, color="k", ls=":", lw=1, label="jump (2 cells)")
    for ax in axes:
        ax.set_xlabel("example number")
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def fig_tradeoff(measured: dict[str, Any]) -> Any:
    """Locality against efficiency: one point per mutation reach (and passive learning)."""
    pts = measured["tradeoff"]
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
    for ax, (k, label) in zip(axes, METRICS.items()):
        for pt in pts:
            x = pt["start_distance_cells"]
            y = pt["mean_examples_to_reach"][k]
            ax.scatter([x], [y], color=_color(pt["method"]), s=40, zorder=3)
            ax.annotate(pt["reach"], (x, y), textcoords="offset points", xytext=(5, 4), fontsize=8)
        thr = measured["tests"][k]["threshold"]
        ax.set_xlabel("mean distance of the first examples from the start (cells)")
        ax.set_ylabel("examples to reach passive's error at half the budget")
        ax.set_title(f"{label} (threshold {thr:.3g})", fontsize=9)
    fig.tight_layout()
    return fig


def describe_method(meth: str) -> str:
    """The method's example source and criterion, as the report's table shows them."""
    if meth in READINGS:
        base, changes = READINGS[meth]
        return ", ".join(METHODS[base]) + "; " + ", ".join(f"{k}={v}" for k, v in changes.items())
    if meth.startswith("as-read-"):
        return ", ".join(METHODS[meth[len("as-read-") :]]) + "; the settings as first read"
    if meth == "active-squared":
        return ", ".join(METHODS["active"]) + "; error_kind=squared"
    if meth.startswith("reach-"):
        return ", ".join(METHODS["active"]) + f"; mutation reach {meth[len('reach-') :]}"
    return ", ".join(METHODS.get(meth, ("?",)))


def write_report(
    out_dir: Path,
    runs: dict[str, list[ActiveResult]],
    measured: dict[str, Any],
    claims: list[Claim],
    rows: list[dict[str, Any]],
    arm: Arm,
    ap: ActiveParams,
    meta: dict[str, Any],
) -> Path:
    """The figures (PNG + SVG under ``out_dir/figures``) and ``report.html``."""
    cfg = meta["settings"]
    m = measured
    table = []
    for meth in runs:
        sel = [r for r in rows if r["method"] == meth]
        table.append(
            {
                "method": meth,
                "source, criterion": describe_method(meth),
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
        "generalisation": save_figure(fig_generalisation(runs, m, arm), fig_dir, "generalisation"),
        "exploration": save_figure(fig_exploration(runs, arm, ap.budget), fig_dir, "exploration"),
        "config_space": save_figure(
            fig_config_space(runs, arm, ap.budget), fig_dir, "config_space"
        ),
        "locality": save_figure(fig_locality(runs, arm), fig_dir, "locality"),
    }
    if len(m.get("tradeoff", [])) > 1:
        figs["tradeoff"] = save_figure(fig_tradeoff(m), fig_dir, "tradeoff")
    held = sum(c.passed for c in claims)
    floor = arm.code_resolution()
    blocks: list[tuple] = [
        (
            "text",
            f"Variant '{meta.get('variant', 'as-read')}': {meta.get('variant_note', '')}.\n\n"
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
        *(
            [
                ("heading", "Locality against efficiency"),
                (
                    "figure",
                    figs["tradeoff"]["png"],
                    "One point per mutation reach of the active method (mean over seeds): "
                    "how far its first examples lie from the start, and how many examples it "
                    "needs to reach the error passive learning has at half the budget (never: "
                    f"{ap.budget + 1}).",
                ),
            ]
            if "tradeoff" in figs
            else []
        ),
        ("heading", "Configuration"),
        ("config", cfg),
    ]
    path = write_html_report(
        out_dir / "report.html",
        "Zhang et al. sec. 2: active learning robot arm",
        blocks,
        meta={"seeds": meta["seeds"], "run time (s)": f"{meta['run_wall_s']:.1f}"},
    )
    return path

"""The figures of the zhang-arm reproduction: learning curves, Fig. 5, configuration space."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..active.analysis import first_arrival_map, xy_coverage
from ..active.loop import ActiveResult
from ..report.figures import plt
from ..worlds.arm import JOINTS, Arm
from .zhang_arm import COLORS, COVERAGE_AT, METRICS, PRIMARY, READINGS, _angles, _cells


# -- figures -----------------------------------------------------------------------------------
def _band(ax: Any, x: np.ndarray, c: np.ndarray, label: str, color: str) -> None:
    mean = np.nanmean(c, axis=0)
    ax.plot(x, mean, color=color, label=label, lw=1.6)
    if c.shape[0] > 1:
        lo, hi = np.nanquantile(c, [0.1, 0.9], axis=0)
        ax.fill_between(x, lo, hi, color=color, alpha=0.18, lw=0)


def _fig_generalisation(runs: dict[str, list[ActiveResult]], m: dict[str, Any], arm: Arm) -> Any:

    floor = arm.code_resolution()
    fig, axes = plt.subplots(1, 4, figsize=(17, 3.8))
    for ax, (k, label) in zip(axes[:3], METRICS.items()):
        for meth, c in m["curves"][k].items():
            _band(ax, m["ns"], c, meth, COLORS[meth])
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
            ax.plot(q, e, color=COLORS[meth], alpha=0.5, lw=1, label=meth if i == 0 else None)
    ax.set_xscale("log")
    ax.set_xlabel("teacher queries (distinct targets labelled)")
    ax.set_ylabel(METRICS[PRIMARY])
    ax.set_title("the same, against teacher queries (one line per seed)", fontsize=9)
    fig.tight_layout()
    return fig


def _fig_exploration(runs: dict[str, list[ActiveResult]], arm: Arm, budget: int) -> Any:

    g = arm.p.grid_n
    shown = [m for m in ("active", "passive", "generate", *READINGS) if m in runs]
    fig, axes = plt.subplots(1, len(shown), figsize=(4.2 * len(shown), 4.0), layout="constrained")
    axes = np.atleast_1d(axes)
    lo = arm.positions(np.zeros((1, 3), dtype=np.int64))[0]
    s = arm.p.grid_step
    ext = [lo[0] - s / 2, lo[0] + s * (g - 0.5), lo[1] - s / 2, lo[1] + s * (g - 0.5)]
    im = None
    for ax, meth in zip(axes, shown):
        r = runs[meth][0]
        amap = first_arrival_map(_cells(r), g).astype(float)
        amap[amap < 0] = np.nan
        # Darker = earlier, as in Fig. 5; x horizontal, y vertical, start at the bottom left.
        im = ax.imshow(
            amap.T,
            origin="lower",
            extent=ext,
            cmap="Greys_r",
            vmin=0,
            vmax=1.15 * budget,
            aspect="equal",
        )
        empty = np.argwhere(np.isnan(amap))
        for ix, iy in empty:
            ax.plot(lo[0] + s * ix, lo[1] + s * iy, "x", color="C3", ms=4, mew=0.8)
        st = _cells(r)[0]
        ax.plot(lo[0] + s * st[0], lo[1] + s * st[1], "o", mfc="none", mec="C1", ms=9, mew=1.5)
        cov = xy_coverage(_cells(r), g, min(COVERAGE_AT, budget))
        ax.set_title(f"{meth}, seed {r.seed}: {cov:.0%} of columns", fontsize=9)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
    fig.colorbar(im, ax=axes.tolist(), label="example number of first arrival (x: never)")
    return fig


def _fig_config_space(runs: dict[str, list[ActiveResult]], arm: Arm, budget: int) -> Any:

    pairs = [(1, 2), (2, 3), (0, 1)]
    shown = [m for m in ("active", "passive", "active-config") if m in runs]
    fig, axes = plt.subplots(
        len(shown), 3, figsize=(13, 3.9 * len(shown)), squeeze=False, layout="constrained"
    )
    everything = arm.inverse_kinematics(arm.positions(arm.grid_indices()))
    sc = None
    for row, meth in zip(axes, shown):
        r = runs[meth][0]
        ang = _angles(arm, r)
        order = np.arange(len(ang))
        for ax, (a, b) in zip(row, pairs):
            ax.scatter(everything[:, a], everything[:, b], s=3, c="0.85", lw=0)
            sc = ax.scatter(
                ang[:, a], ang[:, b], s=9, c=order, cmap="viridis", vmin=0, vmax=budget, lw=0
            )
            ax.set_xlabel(f"{JOINTS[a]} (deg)")
            ax.set_ylabel(f"{JOINTS[b]} (deg)")
            ax.set_title(f"{meth}, seed {r.seed}", fontsize=9)
    fig.colorbar(sc, ax=axes.ravel().tolist(), label="example number (grey: all 1000 targets)")
    return fig


def _fig_locality(runs: dict[str, list[ActiveResult]], arm: Arm) -> Any:

    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
    for meth in ("active", "passive", "generate", *READINGS):
        if meth not in runs:
            continue
        for i, r in enumerate(runs[meth]):
            c = _cells(r)
            d0 = np.linalg.norm(c - c[0], axis=1) * arm.p.grid_step
            dn = np.array([e["nearest_mm"] for e in r.examples])
            kw = {"color": COLORS[meth], "alpha": 0.45, "lw": 0.9}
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

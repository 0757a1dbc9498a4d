"""Figures of the arm world: the workspace explored (Fig. 5) and the joint-angle space.

Drawn from the grid cells and joint angles of training examples
(:class:`evobrains.worlds.arm.Arm`); used by the Zhang et al. arm reproduction and by the
report of one arm run (:func:`run_blocks`: learning curves and Fig. 5 from its directory).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..active.analysis import first_arrival_map
from ..runs import ACTIVE_METRICS_HEADER, RunDir, load_active_result
from ..worlds.arm import JOINTS, Arm
from .figures import plt, save_figure

__all__ = ["plot_first_arrival", "plot_joint_pair", "run_blocks", "ERRORS"]

# The errors on all grid targets that an arm run's metrics.csv holds, with their axis labels.
ERRORS = {
    "bit_error_rate": "bit error rate",
    "angle_error_deg": "joint-angle error (deg)",
    "hand_error_mm": "hand error (mm)",
}


def plot_first_arrival(ax: Any, arm: Arm, cells: np.ndarray, *, vmax: float) -> Any:
    """The xy projection of the workspace, each column shaded by the number of the first
    example in it (darker = earlier, as in Fig. 5; x: never; circle: the first example).
    ``cells`` (n, 3) grid indices in arrival order; returns the image (for a colour bar)."""
    g = arm.p.grid_n
    lo = arm.positions(np.zeros((1, 3), dtype=np.int64))[0]
    s = arm.p.grid_step
    ext = [lo[0] - s / 2, lo[0] + s * (g - 0.5), lo[1] - s / 2, lo[1] + s * (g - 0.5)]
    amap = first_arrival_map(cells, g).astype(float)
    amap[amap < 0] = np.nan
    # x horizontal, y vertical, start at the bottom left.
    im = ax.imshow(
        amap.T,
        origin="lower",
        extent=ext,
        cmap="Greys_r",
        vmin=0,
        vmax=vmax,
        aspect="equal",
    )
    empty = np.argwhere(np.isnan(amap))
    for ix, iy in empty:
        ax.plot(lo[0] + s * ix, lo[1] + s * iy, "x", color="C3", ms=4, mew=0.8)
    st = cells[0]
    ax.plot(lo[0] + s * st[0], lo[1] + s * st[1], "o", mfc="none", mec="C1", ms=9, mew=1.5)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    return im


def plot_joint_pair(
    ax: Any, everything: np.ndarray, angles: np.ndarray, a: int, b: int, *, vmax: float
) -> Any:
    """Joints ``a`` against ``b`` (deg): every target in grey (``everything`` (T, 4)), the
    examples' ``angles`` (n, 4) coloured by arrival; returns the scatter (for a colour bar)."""
    ax.scatter(everything[:, a], everything[:, b], s=3, c="0.85", lw=0)
    sc = ax.scatter(
        angles[:, a], angles[:, b], s=9, c=np.arange(len(angles)), cmap="viridis", vmin=0,
        vmax=vmax, lw=0,
    )  # fmt: skip
    ax.set_xlabel(f"{JOINTS[a]} (deg)")
    ax.set_ylabel(f"{JOINTS[b]} (deg)")
    return sc


def run_blocks(run_dir: Path, config: Any) -> list[tuple]:
    """The report blocks of one arm run (an :class:`~evobrains.config.ArmConfig`): learning
    curves from metrics.csv, and once the run is finished its summary and Fig. 5."""
    rd = RunDir(run_dir, ACTIVE_METRICS_HEADER)
    m = rd.metrics()
    blocks: list[tuple] = [("text", config.run.description or f"arm run: {config.run.method}")]
    if m["round"].size:
        fig, axes = plt.subplots(1, len(ERRORS), figsize=(11, 3.2))
        for ax, (key, label) in zip(axes, ERRORS.items()):
            ax.plot(m["examples"], m[key], marker=".", ms=3)
            ax.set_xlabel("training examples")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        fig.tight_layout()
        paths = save_figure(fig, rd.figures_dir, "learning_curves")
        blocks += [
            ("heading", "Learning curves"),
            ("figure", paths["png"], "Errors on all grid targets after each round, against "
             "the training examples of that round."),
        ]  # fmt: skip
    if (rd.path / "result.json").is_file():
        result = load_active_result(rd.path)
        blocks += [("heading", "Result"), ("table", [result.summary()])]
        arm = Arm(config.arm)
        cells = arm.grid_indices()[result.example_ids()]
        fig, ax = plt.subplots(figsize=(4.6, 4.0))
        im = plot_first_arrival(ax, arm, cells, vmax=len(cells))
        fig.colorbar(im, ax=ax, label="first example in the column")
        paths = save_figure(fig, rd.figures_dir, "exploration")
        caption = ("Fig. 5: the xy projection of the workspace, each column shaded by its "
                   "first training example (darker = earlier).")  # fmt: skip
        blocks.append(("figure", paths["png"], caption))
    return blocks

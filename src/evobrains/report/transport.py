"""Figures of the transport world: the team's paths (Fig. 8), the SOM winner while the RNN
settles (Fig. 10), and an animation of an episode.

Drawn from a trace (:meth:`evobrains.worlds.transport.TransportProblem.trace`); used by run
reports (:func:`run_figures`) and by the Zhang et al. reproduction's figures.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..seeding import TEST_GENERATION, episode_seeds
from .figures import plt

__all__ = ["plot_paths", "plot_settling", "animate", "run_figures"]


def plot_paths(ax: Any, trace: dict[str, Any], *, title: str = "", legend: bool = True) -> None:
    """Robots' paths toward the table with the obstacles (Fig. 8); axes in cells."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Rectangle

    W, H = trace["grid"]
    tw, th = trace["table_size"]
    osz = trace["obstacle_size"]
    for ox, oy in trace["obstacles"]:
        ax.add_patch(Rectangle((ox - 0.5, oy - 0.5), osz, osz, color="0.35"))
    tx, ty = trace["table"][0]
    ax.add_patch(Rectangle((tx - 0.5, ty - 0.5), tw, th, color="tab:brown", alpha=0.8))
    if not np.array_equal(trace["table"][0], trace["table"][-1]):
        tx, ty = trace["table"][-1]
        ax.add_patch(Rectangle((tx - 0.5, ty - 0.5), tw, th, fill=False, ec="tab:brown", ls="--"))
    pos = trace["positions"]
    for r in range(pos.shape[1]):
        line = ax.plot(pos[:, r, 0], pos[:, r, 1], "-", lw=1.5, alpha=0.85)[0]
        ax.plot(pos[0, r, 0], pos[0, r, 1], "o", color=line.get_color(), ms=5)
        ax.plot(pos[-1, r, 0], pos[-1, r, 1], "s", color=line.get_color(), ms=6)
    ax.set_xlim(-0.5, W - 0.5)
    ax.set_ylim(-0.5, H - 0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (cells)")
    ax.set_ylabel("y (cells)")
    ax.tick_params(labelsize=7)
    if legend:
        handles = [
            Line2D([], [], color="0.3", marker="o", ls="-", ms=5, label="path from start"),
            Line2D([], [], color="0.3", marker="s", ls="", ms=6, label="end"),
            Patch(color="tab:brown", alpha=0.8, label="table"),
            Patch(color="0.35", label="obstacle"),
        ]
        ax.legend(handles=handles, fontsize=7, loc="lower right", framealpha=0.8)
    if title:
        ax.set_title(title, fontsize=9)


def plot_settling(
    ax: Any, trace: dict[str, Any], *, settle: int = 4, step: int | None = None, who: str = ""
) -> int:
    """SOM winner of robot 0 against RNN iterations (Fig. 10) for input ``step``; by default
    the longest input that settled after oscillating (more than ``settle`` iterations), else
    the first that hit the cap; returns the step shown. ``who`` prefixes the title."""
    per_it = trace["som_winner_per_iteration"]
    its = trace["iterations"][:, 0]
    cap = per_it.shape[1]
    if step is None:
        osc = np.flatnonzero((its < cap) & (its > settle))
        step = int(osc[np.argmax(its[osc])]) if osc.size else int(np.argmax(its))
    pick = int(step)
    row = per_it[pick][per_it[pick] >= 0]
    ax.step(np.arange(1, row.size + 1), row, where="mid", marker="o", ms=3)
    ax.set_xlabel("RNN iteration")
    ax.set_ylabel("SOM winner (unit)")
    verdict = f"settled on {row[-1]}" if row.size < cap else "no settling within the cap"
    ax.set_title(f"{who}step {pick}: {verdict} after {row.size} iterations", fontsize=9)
    ax.grid(alpha=0.3)
    return pick


def animate(trace: dict[str, Any], path: Path) -> Path:
    """A GIF of one traced episode: the robots' paths growing step by step."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    fig, ax = plt.subplots(figsize=(3.6, 3.6))
    pos = trace["positions"]

    def frame(t: int) -> None:
        ax.clear()
        sub = dict(trace, positions=pos[: t + 1], table=trace["table"][: t + 1])
        plot_paths(ax, sub, title=f"step {t}", legend=False)

    anim = FuncAnimation(fig, frame, frames=pos.shape[0], interval=120)
    tmp = path.with_suffix(".tmp.gif")
    anim.save(tmp, writer=PillowWriter(fps=8), dpi=60)
    tmp.replace(path)
    plt.close(fig)
    return path


def run_figures(*, problem: Any, config: Any, genome: np.ndarray) -> list[tuple[str, Any, str]]:
    """A run report's figures: the best team's paths (Fig. 8) and its SOM winner while
    settling (Fig. 10), on one held-out episode."""
    seed = int(episode_seeds(config.run.seed, TEST_GENERATION, np.array([0]), 1)[0, 0])
    tr = problem.trace(genome, seed)
    fig1, ax = plt.subplots(figsize=(4.5, 4.5))
    plot_paths(ax, tr, title=f"best team, F = {tr['stats']['fitness']:.1f}")
    fig2, ax2 = plt.subplots(figsize=(5.5, 3.2))
    plot_settling(ax2, tr)
    return [
        ("best_paths", fig1, "Paths of the best team (Fig. 8) on one fresh episode."),
        ("best_settling", fig2, "Its SOM winner while the RNN settles (Fig. 10)."),
    ]

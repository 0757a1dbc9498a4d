"""Registers the ``transport`` task: Zhang et al.'s collective table transport (sec. 3-4).

Config tables: ``[world]`` (:class:`~evobrains.worlds.transport.TransportParams`) and
``[brain]`` (:class:`~evobrains.brains.multinet.MultinetParams`). The run report adds the
best team's paths (Fig. 8) and its SOM winner during settling (Fig. 10).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..brains.multinet import MultinetParams
from ..worlds.transport import TransportParams, TransportProblem
from .tasks import Task, register

__all__ = ["build", "figures", "plot_paths", "plot_settling"]


def build(sections: dict[str, Any], seed: int) -> TransportProblem:
    return TransportProblem(sections["world"], sections["brain"])


def plot_paths(ax: Any, trace: dict[str, Any], *, title: str = "") -> None:
    """Robots' paths toward the table with the obstacles (Fig. 8)."""
    from matplotlib.patches import Rectangle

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
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title, fontsize=9)


def plot_settling(ax: Any, trace: dict[str, Any], *, settle: int = 4) -> int:
    """SOM winner of robot 0 against RNN iterations (Fig. 10): the longest input that settled
    after oscillating (more than ``settle`` iterations), else the first that hit the cap;
    returns the step shown."""
    per_it = trace["som_winner_per_iteration"]
    its = trace["iterations"][:, 0]
    cap = per_it.shape[1]
    osc = np.flatnonzero((its < cap) & (its > settle))
    pick = int(osc[np.argmax(its[osc])]) if osc.size else int(np.argmax(its))
    row = per_it[pick][per_it[pick] >= 0]
    ax.step(np.arange(1, row.size + 1), row, where="mid", marker="o", ms=3)
    ax.set_xlabel("RNN iteration")
    ax.set_ylabel("SOM winner (unit)")
    verdict = f"settled on {row[-1]}" if row.size < cap else "no settling within the cap"
    ax.set_title(f"step {pick}: {verdict} after {row.size} iterations", fontsize=9)
    ax.grid(alpha=0.3)
    return pick


def figures(run_dir: Path, problem: TransportProblem, config: Any, genome: np.ndarray) -> list:
    from ..report.figures import plt
    from ..seeding import episode_seeds

    seed = int(episode_seeds(config.run.seed, 10**6, np.array([0]), 1)[0, 0])
    tr = problem.trace(genome, seed)
    fig1, ax = plt.subplots(figsize=(4.5, 4.5))
    plot_paths(ax, tr, title=f"best team, F = {tr['stats']['fitness']:.1f}")
    fig2, ax2 = plt.subplots(figsize=(5.5, 3.2))
    plot_settling(ax2, tr)
    return [("Paths of the best team (Fig. 8)", fig1), ("SOM winner while settling", fig2)]


register(
    Task(
        name="transport",
        summary="collective table transport by a cloned team of chaotic multinet robots "
        "(Zhang et al.)",
        sections={"world": TransportParams, "brain": MultinetParams},
        build=build,
        figures=figures,
    )
)

"""Figures of the foraging world: paths, activations over time, Hinton diagrams, animation.

Drawn from a trace (:meth:`evobrains.worlds.foraging.ForagingProblem.trace`); used by run
reports (:func:`run_figures`) and by the Capi & Doya reproduction's figures.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..seeding import held_out_seeds
from ..worlds.foraging import episode_stats
from .figures import plt

__all__ = [
    "COLOURS",
    "NAMES",
    "draw_arena",
    "plot_trajectory",
    "visit_legend",
    "hinton",
    "activations_figure",
    "animate",
    "run_figures",
]

COLOURS = ("tab:red", "tab:blue", "tab:green")  # food, water, nest (sec. 3.1)
NAMES = ("food", "water", "nest")


def draw_arena(ax: Any, size: float, landmarks: np.ndarray, title: str) -> None:
    ax.set_xlim(0, size)
    ax.set_ylim(0, size)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=9)
    for j in range(3):
        x, y = landmarks[j]
        ax.scatter(
            [x], [y], s=140, marker="s", color=COLOURS[j], edgecolor="k", zorder=3, label=NAMES[j]
        )
        ax.add_patch(plt.Circle((x, y), 0.15, fill=False, color=COLOURS[j], lw=0.6, ls=":"))


def _label_side(p: np.ndarray, centre: np.ndarray, size: float) -> tuple[int, int]:
    """Which side of a landmark its visit numbers go: away from the other landmarks, but
    never off the arena."""
    side = []
    for k in range(2):
        s = 1 if p[k] >= centre[k] else -1
        if p[k] > size - 1.2:
            s = -1
        elif p[k] < 1.2:
            s = 1
        side.append(s)
    return side[0], side[1]


def plot_trajectory(
    ax: Any,
    trace: dict[str, Any],
    *,
    size: float = 5.0,
    t0: int = 0,
    t1: int | None = None,
    title: str = "",
    number: bool = True,
    per_row: int = 4,
) -> None:
    """Path from step t0 to t1, landmarks of step t0, and the visits numbered in the order
    they happen (green: in sequence, red: out of sequence). The numbers of each landmark
    are set out in rows of ``per_row`` beside it, on the side away from the others, so
    that they never overlap."""
    import matplotlib.patheffects as pe

    t1 = trace["pose"].shape[0] if t1 is None else t1
    pose = trace["pose"][t0:t1]
    lms = trace["landmarks"][t0]
    visit, goal = trace["visit"][t0:t1], trace["goal"][t0:t1]
    at = np.flatnonzero(visit >= 0)
    n_ok = int(np.sum(visit[at] == goal[at]))
    if number and title:
        title = f"{title}\n{n_ok} in order, {at.size - n_ok} wrong"
    draw_arena(ax, size, lms, title)
    ax.plot(pose[:, 0], pose[:, 1], color="0.35", lw=0.8, zorder=2)
    ax.scatter([pose[0, 0]], [pose[0, 1]], marker="^", s=50, color="k", zorder=4, label="start")
    if not number:
        return
    centre = lms.mean(axis=0)
    count = [0, 0, 0]
    ncols = [min(per_row, max(1, int(np.sum(visit[at] == j)))) for j in range(3)]
    halo = [pe.withStroke(linewidth=2, foreground="white")]
    for k, t in enumerate(at, start=1):
        j = int(visit[t])
        sx, sy = _label_side(lms[j], centre, size)
        col, row = count[j] % per_row, count[j] // per_row
        count[j] += 1
        dx = 10 + 12 * col if sx > 0 else -10 - 12 * (ncols[j] - 1 - col)
        dy = sy * (7 + 9 * row)
        ax.annotate(
            str(k),
            lms[j],
            xytext=(dx, dy),
            textcoords="offset points",
            ha="center",
            va="center",
            fontsize=6.5,
            color="darkgreen" if visit[t] == goal[t] else "crimson",
            weight="bold",
            zorder=5,
            path_effects=halo,
            annotation_clip=False,
        )


def visit_legend(ax: Any) -> None:
    """A figure legend: the landmarks, the start, and the visit numbers' two colours."""
    from matplotlib.lines import Line2D

    handles, _ = ax.get_legend_handles_labels()
    handles += [
        Line2D([], [], ls="", marker="$n$", color="darkgreen", label="n-th visit, in order"),
        Line2D([], [], ls="", marker="$n$", color="crimson", label="n-th visit, wrong"),
    ]
    ax.figure.legend(handles=handles, loc="outside lower center", ncol=6, fontsize=8)


def hinton(ax: Any, matrix: np.ndarray, row_labels: list[str], col_labels: list[str]) -> None:
    """Hinton diagram: square area ~ |w|, white positive, black negative."""
    m = np.asarray(matrix, dtype=np.float64)
    ax.set_facecolor("0.55")
    scale = np.abs(m).max() or 1.0
    for (i, j), w in np.ndenumerate(m):
        side = np.sqrt(abs(w) / scale) * 0.9
        ax.add_patch(
            plt.Rectangle(
                (j - side / 2, i - side / 2),
                side,
                side,
                facecolor="white" if w > 0 else "black",
                edgecolor="none",
            )
        )
    ax.set_xlim(-0.5, m.shape[1] - 0.5)
    ax.set_ylim(m.shape[0] - 0.5, -0.5)
    ax.set_xticks(range(m.shape[1]), col_labels)
    ax.set_yticks(range(m.shape[0]), row_labels)
    ax.set_aspect("equal")


def activations_figure(tr: dict[str, Any], *, changing: bool = True) -> Any:
    """Inputs, memory units and outputs of one episode's trace over time, visits marked."""
    t = tr["t"]
    nm = tr["memory"].shape[1]
    fig, axes = plt.subplots(
        5 + nm, 1, figsize=(10, 1.0 * (5 + nm) + 1), sharex=True, layout="constrained"
    )
    goal_y = {0: 0, 2: 1, 1: 2}  # food, nest, water from the bottom
    axes[0].step(t, [goal_y[int(v)] for v in tr["goal"]], where="post", color="k", lw=0.9)
    axes[0].set_yticks([0, 1, 2], ["F", "N", "W"])
    axes[0].set_ylim(-0.4, 2.4)
    axes[0].set_ylabel("next goal", rotation=0, ha="right")
    axes[1].plot(t, tr["inputs"][:, 0], lw=0.6, color="k")
    axes[1].set_ylabel("angle\n(0: 45° right,\n1: 45° left)", rotation=0, ha="right")
    for j, c in enumerate(("tab:red", "tab:green", "tab:blue")):
        axes[2].plot(t, tr["inputs"][:, 1 + j], lw=0.8, color=c)
    axes[2].set_ylabel("colour\nR G B", rotation=0, ha="right")
    n_tact = tr["inputs"].shape[1] - 4
    for j in range(n_tact):
        axes[3].plot(t, tr["inputs"][:, 4 + j], lw=0.9, color=COLOURS[j])
    axes[3].set_ylabel("tactile\n" + " ".join("FWN"[:n_tact]), rotation=0, ha="right")
    for j in range(nm):
        axes[4 + j].step(t, tr["memory"][:, j], lw=0.9, color="tab:purple", where="post")
        axes[4 + j].set_ylabel(f"memory M{j + 1}", rotation=0, ha="right")
        axes[4 + j].set_ylim(-0.2, 1.2)
    axes[-1].plot(t, tr["outputs"][:, 0], lw=0.8, color="tab:blue", label="left")
    axes[-1].plot(t, tr["outputs"][:, 1], lw=0.6, color="tab:orange", ls="--", label="right")
    axes[-1].set_ylabel("wheels\n(1: 0.5 m/s)", rotation=0, ha="right")
    axes[-1].legend(loc="upper right", fontsize=7, ncol=2)
    axes[-1].set_xlabel("time (s)")
    for ts in np.flatnonzero(tr["visit"] >= 0):
        for ax in axes:
            ax.axvline(t[ts], color=COLOURS[tr["visit"][ts]], lw=0.6, alpha=0.6)
    if changing:
        for ax in axes:
            ax.axvspan(t[len(t) // 3], t[2 * len(t) // 3], color="0.9", zorder=0)
    return fig


def animate(
    trace: dict[str, Any], path: Path, *, every: int = 20, size: float = 5.0, label: str = "LRNN"
) -> Path:
    """A GIF of one episode: the robot, its trail, and the landmarks as they move.

    The axes, ticks and labels are drawn once as a background; each frame restores it and
    draws only what moves (blitting), since laying out the tick labels again was most of a
    frame's cost (15 s for 100 frames of 240 x 240 pixels; now about 1 s)."""
    from PIL import Image

    fig, ax = plt.subplots(figsize=(4, 4), layout="constrained", dpi=60)
    pose, T = trace["pose"], trace["pose"].shape[0]
    lms = trace["landmarks"]
    draw_arena(ax, size, lms[0], f"{label}, t = {trace['t'][0]:.1f} s")
    fig.canvas.draw()  # lay out once: the frames move artists, the axes stay where they are
    fig.set_layout_engine("none")
    squares, rings = ax.collections[:3], ax.patches[:3]
    (trail,) = ax.plot([], [], color="0.5", lw=0.8)
    robot = ax.scatter([pose[0, 0]], [pose[0, 1]], s=60, color="k", zorder=5)
    (heading,) = ax.plot([], [], color="k", lw=1.5)
    moving = sorted([*squares, *rings, trail, robot, heading, ax.title], key=lambda a: a.zorder)
    for art in moving:
        art.set_animated(True)
    fig.canvas.draw()
    background = fig.canvas.copy_from_bbox(fig.bbox)
    images = []
    for t in range(0, T, every):
        ax.set_title(f"{label}, t = {trace['t'][t]:.1f} s", fontsize=9)
        for j in range(3):  # the landmarks as they are at t (the changing world moves them)
            squares[j].set_offsets([lms[t][j]])
            rings[j].set_center(tuple(lms[t][j]))
        lo = max(0, t - 200)
        trail.set_data(pose[lo : t + 1, 0], pose[lo : t + 1, 1])
        robot.set_offsets([pose[t, :2]])
        h = pose[t, 2]
        heading.set_data(
            [pose[t, 0], pose[t, 0] + 0.25 * np.cos(h)], [pose[t, 1], pose[t, 1] + 0.25 * np.sin(h)]
        )
        fig.canvas.restore_region(background)
        for art in moving:
            ax.draw_artist(art)
        images.append(Image.fromarray(np.asarray(fig.canvas.buffer_rgba())).convert("RGB"))
    plt.close(fig)
    tmp = path.with_name(f".tmp-{path.name}")
    images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                   duration=int(1000 / 12), loop=0)  # fmt: skip
    tmp.replace(path)
    return path


def run_figures(*, problem: Any, config: Any, genome: np.ndarray) -> list[tuple[str, Any, str]]:
    """A run report's figures: the best controller's path and activations on one held-out
    episode (the episode seed the reproduction re-measures on first)."""
    seed = int(held_out_seeds(config.run.seed, 1)[0])
    tr = problem.trace(genome, seed)
    st = episode_stats(tr)
    fig, ax = plt.subplots(figsize=(5.2, 5.6), layout="constrained")
    plot_trajectory(
        ax,
        tr,
        size=problem.world.arena_size,
        title=f"best {config.sections['brain'].name}: fitness {st['fitness']:.0f}",
    )
    caption = (
        "The best controller on one fresh episode: its path, the landmarks (at the "
        "start of the episode) and its visits numbered, green in sequence, red not."
    )
    changing = problem.world.environment == "changing"
    act = activations_figure(tr, changing=changing)
    return [("best_trajectory", fig, caption),
            ("best_activations", act, "The same episode over time: next goal, inputs, memory "
             "units (LRNN), wheel outputs; vertical lines mark visits.")]  # fmt: skip

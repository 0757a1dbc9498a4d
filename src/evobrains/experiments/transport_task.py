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

__all__ = [
    "build",
    "figures",
    "plot_paths",
    "plot_settling",
    "start_out_of_sight",
    "winner_period",
    "rnn_period",
]


def build(sections: dict[str, Any], seed: int) -> TransportProblem:
    return TransportProblem(sections["world"], sections["brain"])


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


def start_out_of_sight(problem: TransportProblem, seeds: np.ndarray) -> np.ndarray:
    """Per episode seed (flattened), the fraction of robots that start with the table out of
    sight (farther than ``sight_range``): the layouts in which the Ksight penalty can bite
    before a robot moves."""
    from ..worlds import _transport_kernels as K
    from ..worlds._transport_rng import rng_state

    wi, R = problem._wi, problem.world.n_robots
    pos = np.empty((R, 2), dtype=np.int64)
    obs = np.empty((problem.world.n_obstacles, 2), dtype=np.int64)
    flat = np.asarray(seeds, dtype=np.uint64).ravel()
    out = np.empty(flat.size)
    for i, s in enumerate(flat):
        tx, ty = K.make_layout(rng_state(np.uint64(s)), wi, pos, obs)
        out[i] = np.mean([K._outsight(r, pos, tx, ty, wi) for r in range(R)])
    return out


def winner_period(row: np.ndarray, *, tail: int = 12, max_period: int = 6) -> int:
    """Smallest period p <= ``max_period`` of the last ``tail`` SOM winners of one input
    (``row`` as recorded, -1 after the last iteration); 0 when none (aperiodic or too short).
    p = 1 is a fixed winner, p >= 2 an oscillation between patterns."""
    r = np.asarray(row)
    r = r[r >= 0]
    if r.size < tail:
        return 0
    t = r[-tail:]
    for p in range(1, max_period + 1):
        if np.array_equal(t[p:], t[:-p]):
            return p
    return 0


def rnn_period(
    problem: TransportProblem,
    genome: np.ndarray,
    inputs: np.ndarray,
    *,
    weights: np.ndarray | None = None,
    steps: int = 300,
    max_period: int = 20,
    tol: float = 1e-6,
) -> np.ndarray:
    """For each constant input row, the period of the RNN's pattern x after ``steps``
    iterations from rest with frozen weights (1 = fixed point), 0 when aperiodic within
    ``max_period`` (to ``tol`` in every neuron)."""
    from ..brains import multinet as M

    g = np.atleast_2d(np.asarray(genome, dtype=np.float64))
    scal = M.decode_genomes(g, problem.brain, problem.layout)[0][0]
    t = problem.topology
    w = problem.initial_weights(g[0]) if weights is None else np.asarray(weights)
    n = problem.brain.n_neurons
    out = np.zeros(len(inputs), dtype=np.int64)
    for q, inp in enumerate(np.atleast_2d(inputs)):
        vi = np.ascontiguousarray(t.v @ inp) * scal[M.S_V]
        xi, eta, zeta, x, tmp = (np.zeros(n) for _ in range(5))
        hist = []
        for it in range(steps + max_period):
            M.rnn_update(vi, t.rowptr, t.col, w, xi, eta, zeta, x, tmp, *scal[:4])
            if it >= steps - 1:
                hist.append(x.copy())
        h = np.array(hist)
        for p in range(1, max_period + 1):
            if np.max(np.abs(h[p:] - h[:-p])) < tol:
                out[q] = p
                break
    return out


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

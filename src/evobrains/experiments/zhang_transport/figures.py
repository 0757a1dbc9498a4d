"""The figures and the report page of the zhang-transport reproduction."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ... import seeding
from ...report import save_figure, write_html_report
from ...report.figures import plot_fitness_curves, plt
from ...report.transport import animate, plot_paths, plot_settling
from ...worlds.transport import STAT_NAMES
from ..claims import Claim
from .explain import explain

__all__ = ["draw_all", "write_report"]


def draw_all(out_dir: Path, data: dict[str, Any]) -> list[tuple[dict[str, Path], str]]:
    """Figs. 8-10, the Lyapunov exponents and the animation under ``out_dir/figures``."""
    runs, traces, seeds = data["runs"], data["traces"], data["seeds"]
    gens, curves_best, curves_mean = data["gens"], data["curves_best"], data["curves_mean"]
    lyap_before, lyap_after = data["lyap_before"], data["lyap_after"]
    lyap_learned = data["lyap_learned"]
    fdir = Path(out_dir) / "figures"
    figs = []
    p0 = runs[0][1]
    tr0 = p0.trace(
        runs[0][4][0],
        int(
            seeding.episode_seeds(
                runs[0][0].run.seed, seeding.TEST_GENERATION, np.array([10**6]), 1
            )[0, 0]
        ),
    )
    fig, axs = plt.subplots(1, 2, figsize=(8, 4))
    plot_paths(axs[0], tr0, title=f"generation 0 team, F = {tr0['stats']['fitness']:.1f}")
    plot_paths(axs[1], traces[0], title=f"evolved team, F = {traces[0]['stats']['fitness']:.1f}")
    figs.append(
        (
            save_figure(fig, fdir, "fig8_paths"),
            "Robots' paths (circle: start, square: "
            "end) toward the table (brown) around the obstacles (grey), same episode.",
        )
    )
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    plot_fitness_curves(ax, gens, curves_best, label="best")
    plot_fitness_curves(ax, gens, curves_mean, label="average", linestyle="--")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness F (points, team mean)")
    ax.legend()
    ax.grid(alpha=0.3)
    figs.append(
        (
            save_figure(fig, fdir, "fig9_fitness"),
            f"Best and average fitness per generation, mean over {seeds} seeds (95 % band).",
        )
    )
    fig, ax = plt.subplots(figsize=(6, 3.4))
    plot_settling(ax, traces[0], settle=runs[0][1].brain.settle_iterations)
    figs.append(
        (
            save_figure(fig, fdir, "fig10_som_winner"),
            "SOM winner of robot 0 against RNN iterations for one input (evolved team).",
        )
    )
    fig, ax = plt.subplots(figsize=(5, 3.4))
    ax.boxplot(
        [lyap_before, lyap_after, lyap_learned],
        tick_labels=["generation 0", "evolved best", "evolved best,\nlearned weights"],
    )
    ax.axhline(0, color="k", lw=0.8, label="0: chaos above")
    ax.set_ylabel("largest Lyapunov exponent\n(per RNN iteration)")
    ax.tick_params(axis="x", labelsize=8)
    ax.legend(fontsize=7, loc="lower right")
    figs.append(
        (
            save_figure(fig, fdir, "lyapunov"),
            "Largest Lyapunov exponent of the recurrent layer (mean over a test episode's "
            "inputs; generation 0: 10 individuals per seed, evolved: the best of each seed) "
            "with the initial weights, and with robot 0's weights after the episode.",
        )
    )
    gif = fdir / "evolved_team.gif"
    animate(traces[0], gif)
    figs.append((gif, ""))
    return figs


def write_report(
    out_dir: Path, data: dict[str, Any], claims: list[Claim], figs: list, *, method: str
) -> Path:
    """``report.html``: ``method`` (the driver's paragraph), the claims, what may explain a
    failing one, the figures, the tables."""
    runs, seeds, seed_base, quick = data["runs"], data["seeds"], data["seed_base"], data["quick"]
    col, g0_eps, best_eps = data["col"], data["g0_eps"], data["best_eps"]
    p0 = runs[0][1]
    *figs, (gif, _) = figs
    # -- report ---------------------------------------------------------------------------
    blocks: list[tuple] = [
        ("text", method),
        ("heading", "Claims"),
        ("claims", claims),
    ]
    failing = [c for c in claims if not c.passed]
    if failing:
        blocks.append(("heading", "Failing claims: what was measured, what may explain it"))
        blocks += [("text", f"{c.id}. {explain(c, p0)}") for c in failing]
    for paths, caption in figs:
        blocks.append(("figure", paths["png"], caption))
    blocks += [
        ("figure", gif, "The evolved team of seed " + str(seed_base) + " (animation)."),
        ("heading", "Test episodes (means per robot)"),
        (
            "table",
            [
                {"team": name, **{k: round(float(v[:, col[k]].mean()), 3) for k in STAT_NAMES}}
                for name, v in (("generation 0", g0_eps), ("evolved best", best_eps))
            ],
        ),
        ("heading", "Config"),
        ("config", runs[0][0].to_dict()),
    ]
    return write_html_report(
        Path(out_dir) / "report.html",
        "Zhang et al.: collective table transport",
        blocks,
        meta={"seeds": seeds, "seed_base": seed_base, "quick": quick},
    )

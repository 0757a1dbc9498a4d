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
from .claims import LYAP_KEYS, settle_events
from .explain import explain

__all__ = ["draw_all", "write_report"]


def draw_all(out_dir: Path, data: dict[str, Any]) -> list[tuple[dict[str, Path], str]]:
    """Figs. 8-10, the Lyapunov exponents and the animation under ``out_dir/figures``."""
    runs, traces, seeds = data["runs"], data["traces"], data["seeds"]
    gens, curves_best, curves_mean = data["gens"], data["curves_best"], data["curves_mean"]
    lyap = data["lyapunov"]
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
    k = runs[0][1].brain.settle_iterations
    who, tr, step = _fig10_example(data, k)
    plot_settling(ax, tr, settle=k, step=step, who=who)
    figs.append(
        (
            save_figure(fig, fdir, "fig10_som_winner"),
            "SOM winner of robot 0 against RNN iterations for one input: a Fig. 10-like event "
            f"(the winner changes at least twice, then holds {k} iterations) where one was "
            "found, evolved teams first.",
        )
    )
    col, g0_eps, best_eps = data["col"], data["g0_eps"], data["best_eps"]
    fig, axs = plt.subplots(1, 2, figsize=(7, 3.4))
    labels = ["generation 0", "evolved best"]
    axs[0].boxplot([g0_eps[:, col["away"]], best_eps[:, col["away"]]], tick_labels=labels)
    axs[0].set_ylabel("steps too far from colleagues\n(per robot and episode)")
    axs[1].boxplot(
        [_away_per_moved(g0_eps, col), _away_per_moved(best_eps, col)], tick_labels=labels
    )
    axs[1].set_ylabel("the same per step moved")
    for a in axs:
        a.tick_params(labelsize=8)
        a.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    figs.append(
        (
            save_figure(fig, fdir, "herding"),
            "Herding: steps too far from the nearest colleague per robot (left) and per step "
            "moved (right), generation 0 vs the evolved best, test episodes.",
        )
    )
    fig, ax = plt.subplots(figsize=(6, 3.4))
    ax.boxplot(
        [lyap[key] for key in LYAP_KEYS],
        tick_labels=["gen. 0\nfrozen", "gen. 0\nlearned", "evolved\nfrozen", "evolved\nlearned"],
    )
    ax.axhline(0, color="k", lw=0.8, label="0: chaos above")
    ax.set_ylabel("largest Lyapunov exponent\n(per RNN iteration)")
    ax.tick_params(axis="x", labelsize=8)
    ax.legend(fontsize=7, loc="lower right")
    figs.append(
        (
            save_figure(fig, fdir, "lyapunov"),
            "Largest Lyapunov exponent of the recurrent layer, one value per seed (mean over a "
            "test episode's inputs; generation 0: 10 individuals per seed), with the initial "
            "(frozen) weights and with robot 0's weights after an episode of eq. 3 (learned).",
        )
    )
    gif = fdir / "evolved_team.gif"
    animate(traces[0], gif)
    figs.append((gif, ""))
    return figs


def _away_per_moved(eps: np.ndarray, col: dict[str, int]) -> np.ndarray:
    moved = eps[:, col["steps_moved"]]
    return eps[moved > 0, col["away"]] / moved[moved > 0]


def _fig10_example(data: dict[str, Any], k: int) -> tuple[str, dict[str, Any], int | None]:
    """(title prefix, trace, step) of the first Fig. 10-like event: evolved teams' traces
    first, then generation 0's; else the first evolved trace and its default input."""
    for who, trs in (("evolved, ", data["traces"]), ("generation 0, ", sum(data["traces0"], []))):
        for tr in trs:
            hit = np.flatnonzero(settle_events(tr["som_winner_per_iteration"], k))
            if hit.size:
                return who, tr, int(hit[0])
    return "evolved (no event found), ", data["traces"][0], None


def write_report(
    out_dir: Path,
    data: dict[str, Any],
    claims: list[Claim],
    figs: list,
    *,
    method: str,
    measurements: list[dict[str, Any]] = (),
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
    for m in measurements:
        blocks.append(("heading", f"Measurement (not a claim of the paper): {m['id']}"))
        blocks.append(("text", m["what"] + " " + m["note"] + "."))
        blocks.append(
            (
                "table",
                [
                    {
                        "network": key.replace("_", ", "),
                        "mean": round(v["mean"], 3),
                        "ci95": [round(c, 3) for c in v["ci95"]],
                        "seeds positive": f"{v['seeds_positive']} of {len(v['per_seed'])}",
                        "per seed": [round(c, 3) for c in v["per_seed"]],
                    }
                    for key, v in m["measured"].items()
                    if isinstance(v, dict)
                ],
            )
        )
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
        meta={
            "seeds": seeds,
            "seed_base": seed_base,
            "quick": quick,
            "variant": data["info"].get("variant") or "paper",
        },
    )

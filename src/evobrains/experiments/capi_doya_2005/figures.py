"""The figures of Capi & Doya (2005), Figs. 4-10, an animation, and the report page.

The world's drawing (paths, activations, Hinton diagrams, animation) is
:mod:`evobrains.report.foraging`; this module picks the runs, lays out the paper's figures
and writes the page.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ...report import save_figures, write_html_report
from ...report.figures import plot_fitness_curves, plt
from ...report.foraging import activations_figure, animate, hinton, plot_trajectory, visit_legend
from ..claims import nanmean
from .claims import BRAINS

__all__ = ["draw_all", "write_report", "best_run"]

BRAIN_COLOURS = {"ffnn": "tab:orange", "grnn": "tab:purple", "lrnn": "tab:green"}
LABEL = {"ffnn": "FFNN", "grnn": "GRNN (Elman)", "lrnn": "LRNN"}


def best_run(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """The seed whose best controller scores highest on the fresh test episodes."""
    return max(runs, key=lambda r: (r["stats"]["fitness"], -r["seed"]))


def _phases(T: int) -> list[tuple[int, int]]:
    return [(0, T // 3), (T // 3, 2 * T // 3), (2 * T // 3, T)]


def _fig_fixed(data: dict[str, Any]) -> tuple[Any, str]:
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.8), layout="constrained")
    for ax, b, fig_no in zip(axes, ("ffnn", "grnn"), (4, 5)):
        r = best_run(data["runs"][f"fixed-{b}"])
        tr = r["traces"][0]
        plot_trajectory(
            ax,
            tr,
            title=f"Fig. {fig_no}: {LABEL[b]}, fixed environment\n"
            f"seed {r['seed']}, fitness {tr['fitness']:.0f} in this 100 s episode",
        )
    visit_legend(axes[0])
    return fig, (
        "Figs. 4-5: one 100 s test episode of the best FFNN and GRNN (the seeds whose best "
        "controllers score highest on fresh episodes) in the fixed environment. Visits are "
        "numbered in the order they happen, beside the landmark visited (green: in sequence, "
        "red: out of sequence); dotted circles: the 0.15 m reach radius."
    )


def _curves(runs: list[dict[str, Any]], col: str, share: bool) -> tuple[np.ndarray, np.ndarray]:
    """(x, curves) of ``col`` over the runs: per generation, or, with ``share``, on the share of
    each run (runs of different lengths: a portfolio's seeds report different members)."""
    if not share:
        return runs[0]["metrics"]["generation"], np.array([r["metrics"][col] for r in runs])
    x = np.linspace(0.0, 1.0, 201)
    ys = []
    for r in runs:
        g = np.asarray(r["metrics"]["generation"], dtype=np.float64)
        ys.append(np.interp(x, g / max(g[-1], 1.0), r["metrics"][col]))
    return x, np.array(ys)


def _fig_curves(data: dict[str, Any], env: str) -> tuple[Any, str]:
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharex=True, layout="constrained")
    every = [r for b in BRAINS for r in data["runs"][f"{env}-{b}"]]
    lengths = {tuple(np.asarray(r["metrics"]["generation"]).tolist()) for r in every}
    share = len(lengths) > 1
    for b in BRAINS:
        runs = data["runs"][f"{env}-{b}"]
        if not runs:
            continue
        for ax, col in zip(axes, ("mean", "best")):
            x, curves = _curves(runs, col, share)
            plot_fitness_curves(ax, x, curves, label=LABEL[b], color=BRAIN_COLOURS[b])
    last = None
    for k, b in enumerate(BRAINS):
        runs = data["runs"][f"{env}-{b}"]
        if not runs:
            continue
        last = 1.0 if share else float(runs[0]["metrics"]["generation"][-1])
        re = np.array([r["stats"]["fitness"] for r in runs])
        axes[1].errorbar(
            [last * (1.03 + 0.025 * k)],
            [re.mean()],
            yerr=[re.std()] if re.size > 1 else None,
            fmt="D",
            ms=5,
            color=BRAIN_COLOURS[b],
            capsize=3,
            label=f"{LABEL[b]} best, re-measured" if k == 0 else None,
        )
    all_runs = [r for b in BRAINS for r in data["runs"][f"{env}-{b}"]]
    if all_runs and "policies" in all_runs[0]:
        scripted = float(np.mean([r["policies"]["scripted"] for r in all_runs]))
        for ax in axes:
            ax.set_title(
                f"for scale: the scripted policy (an upper bound) scores {scripted:.1f}",
                fontsize=8,
                loc="right",
                color="0.3",
            )
    for ax, what in zip(axes, ("average fitness of the population", "best fitness")):
        ax.set_xlabel("share of the run (runs of different lengths)" if share else "generation")
        ax.set_ylabel(f"{what}\n(visit rewards per 100 s episode)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower right")
    h, lab = axes[1].get_legend_handles_labels()
    if last is not None:
        axes[1].legend(
            h[-1:], ["best, re-measured (mean +- sd over seeds)"], fontsize=7, loc="upper left"
        )
    n = len(data["runs"][f"{env}-lrnn"])
    return fig, (
        f"Fig. 6 ({env} environment): population-average and best fitness per generation "
        f"as evolution stored them (one episode per evaluation), mean over {n} seeds with a "
        f"95 % band. Diamonds at the right: the same best controllers re-measured on "
        f"{data['episodes']} fresh episodes (mean and sd over seeds); the gap is the luck "
        "that lazy evaluation keeps."
    )


def _fig_changing(
    data: dict[str, Any], arm_prefix: str, brains: tuple[str, ...], fig_no: str
) -> tuple[Any, str]:
    fig, axes = plt.subplots(
        len(brains), 3, figsize=(10, 3.7 * len(brains) + 0.6), squeeze=False, layout="constrained"
    )
    for row, b in enumerate(brains):
        r = best_run(data["runs"][f"{arm_prefix}-{b}"])
        tr = r["traces"][0]
        dt = float(tr["t"][1] - tr["t"][0])
        for col, (t0, t1) in enumerate(_phases(tr["pose"].shape[0])):
            plot_trajectory(
                axes[row, col],
                tr,
                t0=t0,
                t1=t1,
                title=f"{b.upper()} (seed {r['seed']}): environment {col + 1}, "
                f"{t0 * dt:.0f}-{t1 * dt:.0f} s",
            )
    visit_legend(axes[0, 0])
    return fig, (
        f"Fig. {fig_no}: one 100 s test episode of the best controller of each brain (the "
        "seed whose best scores highest on fresh episodes), cut into the three phases of "
        "the changing environment (food and water swap at T/3 = 33 s and back at 2T/3); "
        "visits numbered per phase in the order they happen, beside the landmark visited "
        "(green: in sequence, red: out of sequence)."
    )


def _fig_activations(data: dict[str, Any]) -> tuple[Any, str]:
    r = best_run(data["runs"]["changing-lrnn"])
    return activations_figure(r["traces"][0]), (
        "Fig. 8: the best LRNN over one test episode of the changing environment (seed "
        f"{r['seed']}): the sequence's next goal, the inputs, the binary memory units and the "
        "wheel outputs. Vertical lines mark visits in the landmark's colour (red food, blue "
        "water, green nest); the grey band is the middle third, when food and water are "
        "swapped."
    )


def _fig_hinton(data: dict[str, Any]) -> tuple[Any, str]:
    r = best_run(data["runs"]["changing-lrnn"])
    d = r["problem"].describe(r["genome"])
    w_im, w_mm = np.array(d["w_im"]), np.array(d["w_mm"])
    nm = w_im.shape[1]
    names = ["angle", "R", "G", "B", "T_F", "T_W", "T_N"][: w_im.shape[0]]
    rows = names + [f"M{j + 1}(t-1)" for j in range(nm)]
    fig, ax = plt.subplots(figsize=(2.2 + 0.7 * nm, 5.5), layout="constrained")
    hinton(ax, np.vstack([w_im, w_mm]) if nm else w_im, rows, [f"M{j + 1}" for j in range(nm)])
    ax.set_title("weights into the memory units", fontsize=9)
    ax.set_xlabel("to memory unit")
    ax.set_ylabel("from input or memory unit (t - 1)")
    thr = ", ".join(f"{v:.3f}" for v in d["thresh"])
    init = " ".join(str(int(v)) for v in d["m0"])
    return fig, (
        "Fig. 9: Hinton diagram of the best LRNN's memory weights (white positive, "
        f"black negative, area ~ |w|). Thresholds {thr}; initial state {init}; "
        f"self/lateral connected units {list(map(int, d['connected']))}."
    )


def _fig_hardware(data: dict[str, Any]) -> tuple[Any, str]:
    fig, ax = plt.subplots(figsize=(6, 3.4), layout="constrained")
    x = np.arange(3)
    for k, (key, lab) in enumerate((("stats", "50 ms (evolved)"), ("stats_90ms", "90 ms"))):
        vals = [
            np.mean([r[key]["correct_visits"] for r in data["runs"][f"changing-{b}"]])
            for b in BRAINS
        ]
        ax.bar(x + (k - 0.5) * 0.38, vals, width=0.38, label=lab)
    ax.set_xticks(x, [LABEL[b] for b in BRAINS])
    ax.set_ylabel("in-order visits per episode")
    ax.legend()
    ax.grid(axis="y", alpha=0.3)
    return fig, (
        "Sec. 5: controllers evolved at a 50 ms control period run at the hardware's "
        "90 ms (changing environment, same test episodes, mean over seeds)."
    )


def draw_all(out_dir: Path, data: dict[str, Any]) -> list[tuple[str, Path, str]]:
    """Every figure as PNG + SVG under out_dir/figures; returns (name, png, caption)."""
    fdir = Path(out_dir) / "figures"
    made = []
    every = {env: tuple(f"{env}-{b}" for b in BRAINS) for env in ("fixed", "changing", "2tactile")}
    specs = [  # (name, arms it needs, drawing)
        ("fig4_5_fixed_trajectories", every["fixed"], lambda: _fig_fixed(data)),
        ("fig6_fitness_changing", every["changing"], lambda: _fig_curves(data, "changing")),
        ("fig6_fitness_fixed", every["fixed"], lambda: _fig_curves(data, "fixed")),
        ("fig7_changing_trajectories", every["changing"],
         lambda: _fig_changing(data, "changing", BRAINS, "7")),
        ("fig8_lrnn_activations", ("changing-lrnn",), lambda: _fig_activations(data)),
        ("fig9_lrnn_memory_hinton", ("changing-lrnn",), lambda: _fig_hinton(data)),
        ("fig10_two_tactile", ("2tactile-lrnn",),
         lambda: _fig_changing(data, "2tactile", ("lrnn",), "10")),
        ("fig6_fitness_two_tactile", every["2tactile"], lambda: _fig_curves(data, "2tactile")),
        ("hardware_90ms", every["changing"], lambda: _fig_hardware(data)),
    ]  # fmt: skip
    if "levels" in data:
        from .levels import levels_figure

        specs.insert(0, ("levels", (), lambda: levels_figure(data["levels"], data["level_names"])))
    ran = {a for a, runs in data["runs"].items() if runs}
    todo = [(name, make) for name, needs, make in specs if set(needs) <= ran]  # --arms
    gif = fdir / "lrnn_changing.gif"
    if "changing-lrnn" in ran:  # first, as one of the longest: drawn beside the figures
        trace = best_run(data["runs"]["changing-lrnn"])["traces"][0]
        todo.insert(0, ("lrnn_changing_animation", lambda: (None, animate(trace, gif))))
    fdir.mkdir(parents=True, exist_ok=True)
    drawn = dict(zip([name for name, _ in todo], save_figures(todo, fdir), strict=True))
    for name, (paths, caption) in drawn.items():
        if paths is not None:
            made.append((name, paths["png"], caption))
    if "lrnn_changing_animation" in drawn:
        caption = "Animation: the best LRNN over one episode of the changing environment."
        made.append(("lrnn_changing_animation", gif, caption))
    return made


def _arm_table(data: dict[str, Any]) -> list[dict[str, Any]]:
    rows = []
    for arm_id, runs in data["runs"].items():
        if not runs:
            continue
        d0 = runs[0]["problem"]
        rows.append(
            {
                "arm": arm_id,
                "seeds": len(runs),
                "final mean fitness": float(np.mean([r["metrics"]["mean"][-1] for r in runs])),
                "final best fitness": float(np.mean([r["metrics"]["best"][-1] for r in runs])),
                "best re-measured": float(np.mean([r["stats"]["fitness"] for r in runs])),
                "scripted policy": float(np.mean([r["policies"]["scripted"] for r in runs])),
                "in-order visits": float(np.mean([r["stats"]["correct_visits"] for r in runs])),
                "wrong visits": float(np.mean([r["stats"]["wrong_visits"] for r in runs])),
                "cycles": float(np.mean([r["stats"]["cycles"] for r in runs])),
                "nest alternation": nanmean([r["stats"]["nest_alternation"] for r in runs]),
                "hidden units": float(
                    np.mean([d0.describe(r["genome"])["n_hidden"] for r in runs])
                ),
            }
        )
    return rows


def _held_sentence(held: int, claims: list, data: dict[str, Any]) -> str:
    """How many claims hold, counting only the claims measured: "0 of 0" read as a verdict."""
    waiting = data.get("not_measured") or []
    if not waiting:
        return f"{held} of {len(claims)} claims hold."
    n = len(claims) + len(waiting)
    if not claims:
        return f"None of the {n} claims is measured yet: their arms are not all run or finished."
    return (
        f"{held} of the {len(claims)} claims measured hold; the other {len(waiting)} of the "
        f"{n} wait for their arms ({', '.join(waiting)})."
    )


def _seed_set_sentence(seeds: list[int]) -> str:
    """Which of the registry's seed sets these seeds are, and what that set may be used for."""
    from .registry import REGISTRY

    name = REGISTRY.seed_set_of(list(seeds))
    if name == "other":
        return "Seeds: outside the registry's development, tuning and evaluation sets."
    return f"Seeds: the registry's {name} set ({REGISTRY.seed_sets[name].role})."


def _bar_blocks(confirmed: list[dict[str, Any]]) -> list[tuple]:
    """Per arm: the seeds at the bar on their confirmation episodes, with the count's range
    over episode noise and the share's interval over layouts (:func:`.bars.bar_count`)."""
    from .bars import CONFIRM_EPISODES, bar_count

    arms = list(dict.fromkeys(c["arm"] for c in confirmed))
    rows = []
    for arm in arms:
        b = bar_count(confirmed, arm)
        rows.append(
            {
                "arm": arm,
                "seeds at the bar": f"{b['at_bar']} of {b['seeds']}",
                "expected over episode noise": f"{b['expected']:.1f}",
                "95 % range over episodes": f"{b['episodes_low']}-{b['episodes_high']}",
                "95 % interval of the share over layouts": (
                    f"{b['layouts_low']:.2f}-{b['layouts_high']:.2f}"
                ),
            }
        )
    n = confirmed[0]["episodes"]
    text = (
        "Seeds at the bar (the registry's sequence-evolved: fitness and nest alternation of "
        f"the reported genome on {n} confirmation episodes of its layout, never used to "
        "choose or tune anything"
        + ("" if n == CONFIRM_EPISODES else f"; {CONFIRM_EPISODES} in a full run")
        + "). Each seed's level is "
        "also bootstrapped over its episodes: the expected count and its 95 % range say how "
        "much of the count is episode noise; the exact binomial interval says what share of "
        "new layouts the search would bring to the bar."
    )
    return [("heading", "Seeds at the bar"), ("text", text), ("table", rows)]


def write_report(
    out_dir: Path,
    data: dict[str, Any],
    claims: list,
    figs: list,
    info: dict[str, Any],
    timing: dict[str, Any],
    explanations: dict[str, str] | None = None,
) -> Path:
    held = sum(c.passed for c in claims)
    variant = info.get("variant", "paper")
    from .qd_readings import archive_search

    R = data["runs"]
    # what the runs ran, not what the variant is called (a user's own file may name anything)
    qd = archive_search(R, tuple(a for a in R if R[a]))
    searcher = "a quality-diversity search (MAP-Elites)" if qd else "GAOT's GA"
    verdict = _held_sentence(held, claims, data)
    intro = (
        "This page reproduces Capi, G. & Doya, K. (2005), Evolution of neural architecture "
        "fitting environmental dynamics, Adaptive Behavior 13(1). Every arm was evolved with "
        f"{searcher} for seeds {info['seeds']}; every best controller was then re-measured on "
        f"{data['episodes']} fresh episodes that evolution never saw. {verdict}"
        " A claim that does not hold is reported with its numbers; see "
        "docs/capi-doya-2005.md for what may explain it."
    )
    have = sum(len(runs) for runs in data["runs"].values())
    want = len(data["runs"]) * len(info["seeds"])
    if have < want:  # a reproduction in progress, or an archive of one
        intro += (
            f" So far {have} of its {want} runs have finished and are reported here; the "
            "others are in none of these numbers."
        )
    intro += f"\n\nVariant: {variant}, {info.get('variant_note', 'the paper configuration')}."
    if info.get("quick"):
        intro += (
            "\n\nThis is a --quick run: a budget far below the paper's (population "
            "and generations in the configuration below). Its claims are a smoke test, "
            "not evidence."
        )
    intro += "\n\n" + _seed_set_sentence(info["seeds"])
    blocks: list[tuple] = [("text", intro)]
    if data.get("confirmed"):
        blocks += _bar_blocks(data["confirmed"])
    if "levels" in data:
        from .levels import (
            STATE_GOAL,
            STATE_GOAL_NOTE,
            levels_table,
            order_summary,
            seed_levels,
            seed_levels_summary,
        )

        per_seed = seed_levels(
            data.get("remeasured", []),
            data.get("ceilings"),
            data.get("confirmed"),
            data.get("tuned"),
        )
        blocks += [
            ("heading", "What each brain can represent, and what search finds"),
            *[("figure", png, cap) for name, png, cap in figs if name == "levels"],
            ("table", levels_table(data["levels"], data["level_names"])),
            ("text", order_summary(data["levels"], data["level_names"])),
        ]
        if per_seed:
            blocks += [
                ("heading", "Per seed: the level each search reached"),
                ("text", seed_levels_summary(per_seed, tuned=data.get("tuned") is not None)),
                ("table", per_seed),
            ]
            if any(STATE_GOAL in r for r in per_seed):
                blocks.append(("text", STATE_GOAL_NOTE))
        if data.get("portfolio"):
            from .portfolio import choice_table

            blocks += [
                ("text", "The choice between the member searches: each member's genome on "
                         "the seed's selection episodes (never the test episodes), and "
                         "whether it passed its alternation gate; the member chosen is the "
                         "one with the higher selection score among those through the gate "
                         "(all, when none passed), a tie going to the first."),
                ("table", choice_table(data["portfolio"])),
            ]  # fmt: skip
        figs = [f for f in figs if f[0] != "levels"]
    blocks += [("heading", "Claims"), ("claims", claims)]
    if data.get("not_measured"):
        blocks.append(("text", "Not measured (their arms were not run, or not all of their "
                               "seeds have finished): "
                               + ", ".join(data["not_measured"]) + "."))  # fmt: skip
    from .levels import claims_side_by_side

    both = claims_side_by_side(claims, info.get("compare"), variant,
                               info.get("compare_variant", "other"))  # fmt: skip
    if both:
        blocks += [("heading", "The claims under both searches"), ("table", both)]
    if explanations:
        blocks.append(("heading", "What was measured and what may explain it"))
        blocks += [("text", f"{cid}: {text}") for cid, text in explanations.items()]
    blocks += [
        ("heading", "Arms"),
        ("table", _arm_table(data)),
        ("heading", "Figures"),
    ]
    blocks += [("figure", png, cap) for _, png, cap in figs]
    first = next(iter(r for runs in data["runs"].values() for r in runs))
    blocks += [
        (
            "heading",
            "Configuration (LRNN, changing environment; other arms differ only in brain and world)",
        ),
        ("config", next(iter(data["runs"].get("changing-lrnn") or [first]))["config"].to_dict()),
        (
            "table",
            [
                {
                    "variant": variant,
                    "overrides": " ".join(info.get("overrides", [])) or "(none)",
                    "seeds": str(info["seeds"]),
                    "backend": info.get("backend", ""),
                }
            ],
        ),
    ]
    meta = {f"time {k}": f"{v:.1f} s" for k, v in timing.items() if v is not None}
    return write_html_report(
        Path(out_dir) / "report.html",
        "Capi & Doya 2005, reproduced by evobrains",
        blocks,
        meta=meta,
    )

"""``evobrains reproduce zhang-transport``: Zhang et al., sec. 3-4, collective table transport.

The method, as the paper runs it: a homogeneous team of 4 robots (one multinet brain cloned
into each, every clone learning on its own) is evolved by the steady-state EA of eq. 11 (5 %
replaced per round) for 200 generations on the fitness of eq. 10; then the evolved team's
paths (Fig. 8), the best and average fitness per generation (Fig. 9) and the SOM winner
while the RNN settles (Fig. 10) are shown. We add the largest Lyapunov exponent of the
recurrent layer before and after evolution, an animation, and four measured claims.

"Generation 0" is the EA's initial population, redrawn from the run seed exactly as the EA
drew it. Comparisons use fresh test episodes that no run saw (generation number 10**6).
"""

from __future__ import annotations

import pathlib
from typing import Any

import numpy as np

from .. import seeding
from ..config import load_config
from ..report import save_figure, write_html_report
from ..report.figures import plot_fitness_curves, plt
from ..runs import RunDir, load_checkpoint, run_experiment
from ..worlds import _transport_kernels as K
from ..worlds.transport import STAT_NAMES, TransportProblem
from .claims import Claim, bootstrap_ci, mann_whitney_greater, write_claims
from .tasks import build_problem
from .transport_task import plot_paths, plot_settling

__all__ = ["reproduce", "DEFAULT_SEEDS", "QUICK_SEEDS"]

DEFAULT_SEEDS = 5
QUICK_SEEDS = 2
PRESET = "transport-paper"
QUICK = ["population=30", "generations=40", "evaluation.episodes=2"]
TEST_GENERATION = 10**6  # episode seeds of held-out test episodes
ALPHA = 0.05


def _inputs_from_trace(problem: TransportProblem, tr: dict[str, Any], every: int) -> np.ndarray:
    """Robot 0's detector values at every ``every``-th step of a trace."""
    wi = problem._wi
    rows = []
    for t in range(0, tr["moves"].shape[0], every):
        out = np.zeros(K.N_SENSORS)
        tx, ty = tr["table"][t]
        K.sense(0, tr["positions"][t], tx, ty, tr["obstacles"], wi, out)
        rows.append(out)
    return np.array(rows)


def _animate(problem: TransportProblem, tr: dict[str, Any], path: pathlib.Path) -> None:
    from matplotlib.animation import FuncAnimation, PillowWriter

    fig, ax = plt.subplots(figsize=(3.6, 3.6))
    pos = tr["positions"]

    def frame(t: int) -> None:
        ax.clear()
        sub = dict(tr, positions=pos[: t + 1], table=tr["table"][: t + 1])
        plot_paths(ax, sub, title=f"step {t}")

    anim = FuncAnimation(fig, frame, frames=pos.shape[0], interval=120)
    tmp = path.with_suffix(".tmp.gif")
    anim.save(tmp, writer=PillowWriter(fps=8), dpi=60)
    tmp.replace(path)
    plt.close(fig)


def reproduce(
    out_dir: pathlib.Path,
    *,
    seeds: int,
    seed_base: int,
    quick: bool,
    backend: str = "local",
    progress: bool = True,
) -> list[Claim]:
    out_dir = pathlib.Path(out_dir)
    overrides = (QUICK if quick else []) + [f"evaluation.backend={backend}"]
    n_test = 6 if quick else 20
    rng = seeding.generator(seed_base, seeding.ACTIVE, 0x545250)  # bootstrap draws only

    # -- evolve one team per seed -----------------------------------------------------------
    curves_best, curves_mean, runs = [], [], []
    for s in range(seeds):
        config = load_config(PRESET, overrides, seed=seed_base + s)
        res = run_experiment(
            config,
            out_dir / f"paper-seed{seed_base + s}",
            progress="auto" if progress else "quiet",
            report=False,
        )
        m = np.genfromtxt(res.run_dir / "metrics.csv", delimiter=",", names=True)
        curves_best.append(m["best"])
        curves_mean.append(m["mean"])
        arrays, _ = load_checkpoint(RunDir(res.run_dir).checkpoint_path)
        problem = build_problem(config.problem_spec())
        # the EA's generation 0, redrawn as SteadyStateEA draws it from the run seed
        gen0 = problem.layout.random(
            seeding.generator(config.run.seed, seeding.ALGORITHM), config.run.population
        )
        runs.append((config, problem, res, arrays["population"], gen0))
    gens = np.arange(len(curves_best[0]))
    curves_best, curves_mean = np.array(curves_best), np.array(curves_mean)

    # -- held-out test episodes: generation 0 vs the evolved teams --------------------------
    col = {k: i for i, k in enumerate(STAT_NAMES)}
    g0_rows, fin_rows, best_eps, g0_eps = [], [], [], []
    traces, lyap_before, lyap_after = [], [], []
    for config, problem, res, final_pop, gen0 in runs:
        npop = gen0.shape[0]
        seeds_pop = seeding.episode_seeds(config.run.seed, TEST_GENERATION, np.arange(npop), n_test)
        st0 = problem.episode_stats(gen0, seeds_pop)
        st1 = problem.episode_stats(final_pop, seeds_pop)
        g0_rows.append(st0.mean(axis=1))
        fin_rows.append(st1.mean(axis=1))
        g0_eps.append(st0.reshape(-1, len(STAT_NAMES)))
        bseeds = seeding.episode_seeds(
            config.run.seed, TEST_GENERATION, np.array([10**6]), 4 * n_test
        )
        best_eps.append(problem.episode_stats(res.best_genome[None], bseeds)[0])
        tr = problem.trace(res.best_genome, int(bseeds[0, 0]))
        traces.append(tr)
        inputs = _inputs_from_trace(problem, tr, every=max(1, problem.world.steps // 8))
        lyap_after.append(problem.lyapunov(res.best_genome, inputs).mean())
        lyap_before.extend(problem.lyapunov(g, inputs[:2]).mean() for g in gen0[:10])
    g0_rows, fin_rows = np.vstack(g0_rows), np.vstack(fin_rows)
    g0_eps, best_eps = np.vstack(g0_eps), np.vstack(best_eps)
    lyap_before, lyap_after = np.array(lyap_before), np.array(lyap_after)

    claims = []
    # 1. fitness rises over the generations (Fig. 9)
    mw = mann_whitney_greater(fin_rows[:, col["fitness"]], g0_rows[:, col["fitness"]])
    rises = bool(np.all(curves_best[:, -1] > curves_best[:, 0]))
    rises_mean = bool(np.all(curves_mean[:, -1] > curves_mean[:, 0]))
    claims.append(
        Claim(
            "fitness_rises",
            "Best and average fitness rise over the generations (Fig. 9).",
            {
                "best_first": curves_best[:, 0].tolist(),
                "best_last": curves_best[:, -1].tolist(),
                "mean_first": curves_mean[:, 0].tolist(),
                "mean_last": curves_mean[:, -1].tolist(),
                "retest_final_population_mean_F": mw["mean_a"],
                "retest_generation0_mean_F": mw["mean_b"],
                "p_greater": mw["p_greater"],
            },
            rises and rises_mean and mw["p_greater"] < ALPHA,
            f"per-seed curves from metrics.csv; the populations re-tested on {n_test} fresh "
            "episodes each (one-sided Mann-Whitney, individuals pooled over seeds)",
        )
    )
    # 2. evolved teams end nearer the table, with fewer collisions and out-of-sight steps
    measured, ok = {}, True
    for key in ("final_distance", "collisions", "out_of_sight"):
        t = mann_whitney_greater(g0_eps[:, col[key]], best_eps[:, col[key]])
        measured[key] = {
            "generation0": t["mean_a"],
            "evolved": t["mean_b"],
            "p_generation0_greater": t["p_greater"],
        }
        ok &= bool(t["p_greater"] < ALPHA)
    claims.append(
        Claim(
            "evolved_team_better",
            "Evolved teams end nearer the table, with fewer collisions and out-of-sight steps "
            "than generation 0 (Fig. 8).",
            measured,
            ok,
            f"per robot and episode means; best genome of each seed on {4 * n_test} test "
            f"episodes vs every generation-0 individual on {n_test}; one-sided Mann-Whitney",
        )
    )
    # 3. the SOM winner settles after a period of oscillation (Fig. 10)
    cap, settle = runs[0][1].brain.max_iterations, runs[0][1].brain.settle_iterations
    its = np.concatenate([tr["iterations"].ravel() for tr in traces])
    settled = its < cap
    frac = float(settled.mean())
    osc = float(np.mean(its[settled] > settle)) if settled.any() else 0.0
    claims.append(
        Claim(
            "som_settles",
            "The SOM winner settles after a period of oscillation (Fig. 10).",
            {
                "settled_fraction": frac,
                "oscillated_before_settling": osc,
                "median_iterations_settled": float(np.median(its[settled]))
                if settled.any()
                else None,
                "cap": cap,
                "settle_iterations": settle,
                "episode_settled_fraction_mean": float(best_eps[:, col["settled_fraction"]].mean()),
            },
            frac >= 0.5 and osc >= 0.5,
            "evolved best teams, all robots and steps of one test episode per seed; passes when at "
            "least half of the inputs settle before the cap and at least half of those changed "
            "winner before settling",
        )
    )
    # 4. the recurrent layer is chaotic with the evolved parameters
    ci = bootstrap_ci(lyap_after, rng)
    claims.append(
        Claim(
            "rnn_chaotic",
            "The recurrent layer is chaotic (positive largest Lyapunov exponent) with the evolved "
            "parameters.",
            {
                "lyapunov_evolved": lyap_after.tolist(),
                "ci95": [ci["low"], ci["high"]],
                "lyapunov_generation0_mean": float(lyap_before.mean()),
                "generation0_fraction_positive": float(np.mean(lyap_before > 0)),
            },
            bool(lyap_after.mean() > 0 and (np.isnan(ci["low"]) or ci["low"] > 0)),
            "per RNN iteration, initial (unlearned) weights, inputs from the evolved team's test "
            "episode; mean over inputs per seed",
        )
    )
    write_claims(out_dir / "claims.json", claims)

    # -- figures --------------------------------------------------------------------------
    fdir = out_dir / "figures"
    figs = []
    p0 = runs[0][1]
    tr0 = p0.trace(
        runs[0][4][0],
        int(
            seeding.episode_seeds(runs[0][0].run.seed, TEST_GENERATION, np.array([10**6]), 1)[0, 0]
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
    ax.set_ylabel("fitness F (team mean)")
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
    ax.boxplot([lyap_before, lyap_after], tick_labels=["generation 0", "evolved best"])
    ax.axhline(0, color="k", lw=0.8)
    ax.set_ylabel("largest Lyapunov exponent / iteration")
    figs.append(
        (
            save_figure(fig, fdir, "lyapunov"),
            "Largest Lyapunov exponent of the recurrent layer before and after evolution.",
        )
    )
    gif = fdir / "evolved_team.gif"
    _animate(p0, traces[0], gif)

    # -- report ---------------------------------------------------------------------------
    blocks: list[tuple] = [
        ("text", __doc__.split("\n\n")[1]),
        ("heading", "Claims"),
        ("claims", claims),
    ]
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
    write_html_report(
        out_dir / "report.html",
        "Zhang et al.: collective table transport",
        blocks,
        meta={"seeds": seeds, "seed_base": seed_base, "quick": quick},
    )
    return claims

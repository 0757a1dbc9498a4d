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
from types import SimpleNamespace
from typing import Any

import numpy as np

from .. import seeding
from ..config import load_config
from ..report import save_figure, write_html_report
from ..report.figures import plot_fitness_curves, plt
from ..runs import RunDir, load_checkpoint
from ..runs.runner import load_run_config
from ..worlds import _transport_kernels as K
from ..worlds.transport import STAT_NAMES, TransportProblem
from .claims import Claim, bootstrap_ci, mann_whitney_greater, write_claims
from .tasks import build_problem
from .transport_task import (
    plot_paths,
    plot_settling,
    rnn_period,
    start_out_of_sight,
    winner_period,
)

__all__ = ["reproduce", "build_report", "DEFAULT_SEEDS", "QUICK_SEEDS"]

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
        plot_paths(ax, sub, title=f"step {t}", legend=False)

    anim = FuncAnimation(fig, frame, frames=pos.shape[0], interval=120)
    tmp = path.with_suffix(".tmp.gif")
    anim.save(tmp, writer=PillowWriter(fps=8), dpi=60)
    tmp.replace(path)
    plt.close(fig)


def _pct(v: float | None) -> str:
    return "n/a" if v is None else f"{100 * v:.1f} %"


def _num(v: float | None) -> str:
    return "n/a" if v is None else f"{v:.2f}"


def _explain(claim: Claim, problem: TransportProblem) -> str:
    """What was measured for a failing claim, and what may explain it (report text)."""
    m, w = claim.measured, problem.world
    if claim.id == "fitness_rises":
        return (
            f"Best fitness first/last per seed {m['best_first']} / {m['best_last']}, average "
            f"{m['mean_first']} / {m['mean_last']}; re-tested mean F "
            f"{m['retest_final_population_mean_F']:.2f} vs "
            f"{m['retest_generation0_mean_F']:.2f} for generation 0 (p = {m['p_greater']:.3g})."
        )
    if claim.id == "evolved_team_better":
        parts = [
            f"{k}: generation 0 {v['generation0']:.2f}, evolved {v['evolved']:.2f} "
            f"(p = {v['p_generation0_greater']:.3g})"
            for k, v in m.items()
            if k != "out_of_sight_possible"
        ]
        o = m["out_of_sight_possible"]
        inside = o["out_of_sight_in_those_episodes"]
        other = o["out_of_sight_in_other_episodes"]
        return (
            "Measured per robot and episode: " + "; ".join(parts) + ". "
            f"The table is out of sight only farther than sight_range = {w.sight_range} cells; "
            f"it stands {w.table_gap + 1}-{w.table_gap + w.start_rows} rows above the robots, so "
            f"only {_pct(o['robots_starting_out_of_sight'])} of the robots start out of sight "
            f"(the table more than {w.sight_range} columns to the side; "
            f"{_pct(o['episodes_with_a_robot_starting_out_of_sight'])} of the episodes). "
            "Out-of-sight steps are rare and concentrated in those layouts (mean per robot "
            f"there: generation 0 {_num(inside['generation0'])}, evolved "
            f"{_num(inside['evolved'])}; in the other episodes generation 0 "
            f"{_num(other['generation0'])}, evolved {_num(other['evolved'])}), so with this "
            "geometry the Ksight term is rarely active and the test has little power. The paper "
            "gives no sight range or arena size; the failure says more about the geometry than "
            "about evolution."
        )
    if claim.id == "som_settles":
        per = m["capped_winner_cycle_periods"]
        return (
            f"{_pct(m['settled_fraction'])} of the evolved teams' inputs settle (the same winner "
            f"{m['settle_iterations']} iterations in a row) before the cap of {m['cap']}; "
            f"{_pct(m['oscillated_before_settling'])} of those changed winner first, and "
            f"{_pct(m['settled_in_first_5_steps'])} of them fall in an episode's first 5 steps, "
            "while the SOM is still at its initial weights. Of robot 0's capped inputs, "
            f"{_pct(m['capped_winner_cycle_fraction'])} end in a cycle of winners (counts by "
            f"period 0 = aperiodic, 1..6: {per}); the others keep changing winner. The SOM "
            "learns at every RNN update, as the paper says, so it follows the RNN's patterns "
            "rather than lumping them. With the evolved parameters (frozen weights, constant "
            "input) the RNN's pattern reaches a fixed point for "
            f"{_pct(m['rnn_pattern_fixed_fraction'])} of the inputs, a cycle for "
            f"{_pct(m['rnn_pattern_periodic_fraction'])} and is aperiodic for "
            f"{_pct(m['rnn_pattern_aperiodic_fraction'])}. A single final winner (Fig. 10) needs "
            "the pattern to settle, which these (mostly chaotic, see rnn_chaotic) dynamics do "
            "not do within the cap; the settle test itself was checked by hand and is not "
            "the cause."
        )
    if claim.id == "rnn_chaotic":
        lam = [round(v, 3) for v in m["lyapunov_evolved"]]
        lam_l = [round(v, 3) for v in m["lyapunov_evolved_learned_weights"]]
        logk = [round(v, 2) for v in m["log_k_evolved"]]
        text = (
            "Largest Lyapunov exponent per RNN iteration, mean over the inputs of one test "
            f"episode per seed: {lam} with the initial (genome) weights (95 % interval of the "
            f"mean {[round(v, 3) for v in m['ci95']]}), {lam_l} with robot 0's weights after "
            "the episode's Hebbian learning; positive for "
            f"{_pct(m['evolved_fraction_inputs_positive'])} of the inputs with the initial "
            f"weights (generation 0: mean {m['lyapunov_generation0_mean']:.3f}, "
            f"{_pct(m['generation0_fraction_positive'])} positive). When every neuron saturates "
            "(x = 0 or 1) the traces only decay and the exponent is log k (evolved: "
            f"{logk}), its floor. Evolution selects for behaviour, not for chaos: nothing in "
            "eq. 10 rewards a positive exponent."
        )
        at_floor = int(np.sum(np.isclose(lam_l, logk, atol=0.01)))
        if at_floor:
            text += (
                f" With the learned weights the exponent is log k on {at_floor} of "
                f"{len(logk)} seeds: after an "
                "episode of eq. 3 (co-active neurons strengthen their links, whatever their "
                "sign) every neuron saturates there and the chaos is gone."
            )
        return text
    return ""


def reproduce(
    out_dir: pathlib.Path,
    *,
    seeds: int,
    seed_base: int,
    quick: bool,
    backend: str = "local",
    progress: bool = True,
) -> list[Claim]:
    from ..runs.atomic import atomic_write_json
    from .jobs import run_jobs

    out_dir = pathlib.Path(out_dir)
    overrides = QUICK if quick else []
    seed_list = [seed_base + s for s in range(seeds)]
    jobs = [(load_config(PRESET, overrides, seed=s), out_dir / f"paper-seed{s}") for s in seed_list]
    atomic_write_json(
        out_dir / "reproduce.json",
        {
            "paper": "zhang-transport",
            "seeds": seed_list,
            "quick": quick,
            "backend": backend,
            "overrides": list(overrides),
        },
    )
    run_jobs(jobs, backend=backend, progress=progress, report=False)
    return build_report(out_dir)


def build_report(out_dir: pathlib.Path) -> list[Claim]:
    """Claims, figures and report.html from the run directories alone (no evolution)."""
    import json

    out_dir = pathlib.Path(out_dir)
    info = json.loads((out_dir / "reproduce.json").read_text(encoding="utf-8"))
    seed_list, quick = info["seeds"], info["quick"]
    seeds, seed_base = len(seed_list), seed_list[0]
    n_test = 6 if quick else 10
    rng = seeding.generator(seed_base, seeding.ACTIVE, 0x545250)  # bootstrap draws only

    # -- one evolved team per seed -----------------------------------------------------------
    curves_best, curves_mean, runs = [], [], []
    for s in seed_list:
        rd = RunDir(out_dir / f"paper-seed{s}").require()
        config = load_run_config(rd)
        m = rd.metrics()
        curves_best.append(m["best"])
        curves_mean.append(m["mean"])
        arrays, _ = load_checkpoint(rd.checkpoint_path)
        problem = build_problem(config.problem_spec())
        res = SimpleNamespace(best_genome=np.array(rd.best()["genome"], dtype=np.float64))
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
    traces, lyap_before, lyap_after, lyap_learned = [], [], [], []
    oos0_eps, oos1_eps, lyap_inputs, rnn_periods, k_evolved = [], [], [], [], []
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
        lam = problem.lyapunov(res.best_genome, inputs)
        lyap_after.append(lam.mean())
        learned = problem.learned_weights(res.best_genome, tr)
        lyap_learned.append(problem.lyapunov(res.best_genome, inputs, weights=learned).mean())
        lyap_inputs.append(lam)
        lyap_before.extend(problem.lyapunov(g, inputs[:2]).mean() for g in gen0[:10])
        rnn_periods.append(rnn_period(problem, res.best_genome, inputs))
        k_evolved.append(problem.describe(res.best_genome)["k"])
        oos0_eps.append(start_out_of_sight(problem, seeds_pop))
        oos1_eps.append(start_out_of_sight(problem, bseeds))
    g0_rows, fin_rows = np.vstack(g0_rows), np.vstack(fin_rows)
    oos0_eps, oos1_eps = np.concatenate(oos0_eps), np.concatenate(oos1_eps)
    lyap_inputs, rnn_periods = np.concatenate(lyap_inputs), np.concatenate(rnn_periods)
    lyap_learned = np.array(lyap_learned)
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
    # can the table be out of sight at all? only when it stands > sight_range to the side
    poss0, poss1 = oos0_eps > 0, oos1_eps > 0
    measured["out_of_sight_possible"] = {
        "sight_range": runs[0][1].world.sight_range,
        "robots_starting_out_of_sight": float(np.concatenate([oos0_eps, oos1_eps]).mean()),
        "episodes_with_a_robot_starting_out_of_sight": float(np.concatenate([poss0, poss1]).mean()),
        "out_of_sight_in_those_episodes": {
            "generation0": float(g0_eps[poss0, col["out_of_sight"]].mean())
            if poss0.any()
            else None,
            "evolved": float(best_eps[poss1, col["out_of_sight"]].mean()) if poss1.any() else None,
        },
        "out_of_sight_in_other_episodes": {
            "generation0": float(g0_eps[~poss0, col["out_of_sight"]].mean()),
            "evolved": float(best_eps[~poss1, col["out_of_sight"]].mean()),
        },
    }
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
    steps_idx = np.concatenate(
        [np.repeat(np.arange(len(tr["iterations"])), tr["iterations"].shape[1]) for tr in traces]
    )
    # robot 0's capped inputs: did the winner end in a cycle (oscillation between patterns)?
    per = np.array(
        [
            winner_period(tr["som_winner_per_iteration"][t])
            for tr in traces
            for t in np.flatnonzero(tr["iterations"][:, 0] >= cap)
        ],
        dtype=np.int64,
    )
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
                "settled_in_first_5_steps": float(np.mean(steps_idx[settled] < 5))
                if settled.any()
                else None,
                "capped_winner_cycle_fraction": float(np.mean(per >= 2)) if per.size else None,
                "capped_winner_cycle_periods": np.bincount(per, minlength=7).tolist()
                if per.size
                else [],
                "rnn_pattern_fixed_fraction": float(np.mean(rnn_periods == 1)),
                "rnn_pattern_periodic_fraction": float(np.mean(rnn_periods >= 2)),
                "rnn_pattern_aperiodic_fraction": float(np.mean(rnn_periods == 0)),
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
                "evolved_fraction_inputs_positive": float(np.mean(lyap_inputs > 0)),
                "lyapunov_evolved_learned_weights": lyap_learned.tolist(),
                "log_k_evolved": np.log(k_evolved).tolist(),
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
    _animate(p0, traces[0], gif)

    # -- report ---------------------------------------------------------------------------
    blocks: list[tuple] = [
        ("text", __doc__.split("\n\n")[1]),
        ("heading", "Claims"),
        ("claims", claims),
    ]
    failing = [c for c in claims if not c.passed]
    if failing:
        blocks.append(("heading", "Failing claims: what was measured, what may explain it"))
        blocks += [("text", f"{c.id}. {_explain(c, p0)}") for c in failing]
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

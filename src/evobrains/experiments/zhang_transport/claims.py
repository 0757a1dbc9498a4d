"""The zhang-transport claims, measured from the run directories and held-out episodes:
fitness rises, evolved teams do better than generation 0, the SOM settles, the RNN is chaotic.

:func:`collect` re-measures (test episodes at generation ``seeding.TEST_GENERATION``, which
no run saw; generation 0 redrawn from the run seed exactly as the EA drew it);
:func:`check_claims` turns the measurements into claims. The world and brain diagnostics they
use (:func:`start_out_of_sight`, :func:`winner_period`, :func:`rnn_period`) are here too.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from ... import seeding
from ...brains import multinet as M
from ...kernels.rng import splitmix_state
from ...runs import RunDir, load_checkpoint, load_run_config
from ...tasks import build_problem
from ...worlds import transport_kernel as K
from ...worlds.transport import STAT_NAMES, TransportProblem
from ..claims import ALPHA, Claim, bootstrap_ci, mann_whitney_greater

__all__ = [
    "collect",
    "check_claims",
    "inputs_from_trace",
    "start_out_of_sight",
    "winner_period",
    "rnn_period",
]


def inputs_from_trace(problem: TransportProblem, tr: dict[str, Any], every: int) -> np.ndarray:
    """Robot 0's detector values at every ``every``-th step of a trace."""
    rows = []
    for t in range(0, tr["moves"].shape[0], every):
        out = np.zeros(K.N_SENSORS)
        tx, ty = tr["table"][t]
        K.sense(0, tr["positions"][t], tx, ty, tr["obstacles"], problem.consts, out)
        rows.append(out)
    return np.array(rows)


def start_out_of_sight(problem: TransportProblem, seeds: np.ndarray) -> np.ndarray:
    """Per episode seed (flattened), the fraction of robots that start with the table out of
    sight (farther than ``sight_range``): the layouts in which the Ksight penalty can bite
    before a robot moves."""
    tc, R = problem.consts, problem.world.n_robots
    pos = np.empty((R, 2), dtype=np.int64)
    obs = np.empty((problem.world.n_obstacles, 2), dtype=np.int64)
    flat = np.asarray(seeds, dtype=np.uint64).ravel()
    out = np.empty(flat.size)
    for i, s in enumerate(flat):
        tx, ty = K.make_layout(splitmix_state(np.uint64(s)), tc, pos, obs)
        out[i] = np.mean([K.outsight_flag(r, pos, tx, ty, tc) for r in range(R)])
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


def collect(out_dir: Path) -> dict[str, Any]:
    """Everything the claims and figures need, from the run directories alone: per seed the
    curves, the evolved team, generation 0 redrawn, and their held-out test episodes."""
    out_dir = Path(out_dir)
    info = json.loads((out_dir / "reproduce.json").read_text(encoding="utf-8"))
    seed_list, quick = info["seeds"], info["quick"]
    seeds, seed_base = len(seed_list), seed_list[0]
    n_test = 6 if quick else 10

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
        seeds_pop = seeding.episode_seeds(
            config.run.seed, seeding.TEST_GENERATION, np.arange(npop), n_test
        )
        st0 = problem.episode_stats(gen0, seeds_pop)
        st1 = problem.episode_stats(final_pop, seeds_pop)
        g0_rows.append(st0.mean(axis=1))
        fin_rows.append(st1.mean(axis=1))
        g0_eps.append(st0.reshape(-1, len(STAT_NAMES)))
        bseeds = seeding.episode_seeds(
            config.run.seed, seeding.TEST_GENERATION, np.array([10**6]), 4 * n_test
        )
        best_eps.append(problem.episode_stats(res.best_genome[None], bseeds)[0])
        tr = problem.trace(res.best_genome, int(bseeds[0, 0]))
        traces.append(tr)
        inputs = inputs_from_trace(problem, tr, every=max(1, problem.world.steps // 8))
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
    return {
        "info": info,
        "seed_list": seed_list,
        "quick": quick,
        "seeds": seeds,
        "seed_base": seed_base,
        "n_test": n_test,
        "curves_best": curves_best,
        "curves_mean": curves_mean,
        "runs": runs,
        "gens": gens,
        "col": col,
        "g0_rows": g0_rows,
        "fin_rows": fin_rows,
        "best_eps": best_eps,
        "g0_eps": g0_eps,
        "traces": traces,
        "lyap_before": lyap_before,
        "lyap_after": lyap_after,
        "lyap_learned": lyap_learned,
        "oos0_eps": oos0_eps,
        "oos1_eps": oos1_eps,
        "lyap_inputs": lyap_inputs,
        "rnn_periods": rnn_periods,
        "k_evolved": k_evolved,
    }


def check_claims(data: dict[str, Any]) -> list[Claim]:
    """The four claims, measured (``collect``'s data)."""
    seed_base = data["seed_base"]
    n_test = data["n_test"]
    curves_best = data["curves_best"]
    curves_mean = data["curves_mean"]
    runs = data["runs"]
    col = data["col"]
    g0_rows = data["g0_rows"]
    fin_rows = data["fin_rows"]
    best_eps = data["best_eps"]
    g0_eps = data["g0_eps"]
    traces = data["traces"]
    lyap_before = data["lyap_before"]
    lyap_after = data["lyap_after"]
    lyap_learned = data["lyap_learned"]
    oos0_eps = data["oos0_eps"]
    oos1_eps = data["oos1_eps"]
    lyap_inputs = data["lyap_inputs"]
    rnn_periods = data["rnn_periods"]
    k_evolved = data["k_evolved"]
    rng = seeding.generator(seed_base, seeding.ACTIVE, 0x545250)  # bootstrap draws only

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
    return claims

"""The zhang-transport claims, measured from the run directories and held-out episodes:
fitness rises, evolved teams do better than generation 0, they herd better, the SOM winner
settles after oscillating (Fig. 10); and one measurement that is not a claim of the paper, the
largest Lyapunov exponent of the RNN before and after evolution and lifetime learning.

:func:`collect` re-measures (test episodes at generation ``seeding.TEST_GENERATION``, which
no run saw; generation 0 redrawn from the run seed exactly as the EA drew it);
:func:`measurements` names every number the claims read, and :func:`check_claims` is the
generic evaluator's verdict on them by the registry (``claims.toml``);
:func:`lyapunov_measurement` gives the measurement that is not a claim.
The world and brain diagnostics they use (:func:`start_out_of_sight`, :func:`winner_period`,
:func:`rnn_period`, :func:`settle_events`) are here too.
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
from ...worlds.transport import STAT_NAMES, TransportProblem
from ...worlds.transport import physics as K
from ..claims import Claim, bootstrap_ci
from ..verdicts import judge, load_registry

__all__ = [
    "collect",
    "check_claims",
    "measurements",
    "lyapunov_measurement",
    "REGISTRY",
    "settle_events",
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


def settle_events(per_iteration: np.ndarray, k: int) -> np.ndarray:
    """Fig. 10-like events, per input: the SOM winner changed at least twice, then held for
    at least ``k`` iterations to the input's end. ``per_iteration`` (T, cap): the winner at
    each RNN iteration of each input as a trace records it (-1 after the last); (T,) bool."""
    rows = np.atleast_2d(np.asarray(per_iteration))
    out = np.zeros(rows.shape[0], dtype=np.bool_)
    for i, row in enumerate(rows):
        r = row[row >= 0]
        if r.size < k + 2:
            continue
        changes = np.flatnonzero(r[1:] != r[:-1])
        if changes.size >= 2 and r.size - 1 - changes[-1] >= k:
            out[i] = True
    return out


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
    traces, traces0, lyap = [], [], {k: [] for k in LYAP_KEYS}
    oos0_eps, oos1_eps, lyap_inputs, rnn_periods, k_evolved = [], [], [], [], []
    events0, events1 = [], []  # per seed, per traced episode: share of Fig. 10-like inputs
    for config, problem, res, final_pop, gen0 in runs:
        npop = gen0.shape[0]
        k_hold = problem.brain.settle_iterations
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
        # robot 0 traced: the evolved best on n_test episodes, n_test generation-0 individuals
        # on one episode each
        trs1 = [problem.trace(res.best_genome, int(bseeds[0, e])) for e in range(n_test)]
        trs0 = [problem.trace(gen0[i], int(seeds_pop[i, 0])) for i in range(n_test)]
        events1.append([settle_events(t["som_winner_per_iteration"], k_hold).mean() for t in trs1])
        events0.append([settle_events(t["som_winner_per_iteration"], k_hold).mean() for t in trs0])
        tr = trs1[0]
        traces.append(tr)
        traces0.append(trs0)
        inputs = inputs_from_trace(problem, tr, every=max(1, problem.world.steps // 8))
        lam = problem.lyapunov(res.best_genome, inputs)
        learned = problem.learned_weights(res.best_genome, tr)
        lyap["evolved_frozen"].append(lam.mean())
        lyap["evolved_learned"].append(
            problem.lyapunov(res.best_genome, inputs, weights=learned).mean()
        )
        lyap_inputs.append(lam)
        n0 = min(10, n_test)
        lyap["generation0_frozen"].append(
            np.mean([problem.lyapunov(g, inputs[:2]).mean() for g in gen0[:n0]])
        )
        lyap["generation0_learned"].append(
            np.mean(
                [
                    problem.lyapunov(g, inputs[:2], weights=problem.learned_weights(g, t)).mean()
                    for g, t in zip(gen0[:n0], trs0[:n0])
                ]
            )
        )
        rnn_periods.append(rnn_period(problem, res.best_genome, inputs))
        k_evolved.append(problem.describe(res.best_genome)["k"])
        oos0_eps.append(start_out_of_sight(problem, seeds_pop))
        oos1_eps.append(start_out_of_sight(problem, bseeds))
    g0_rows, fin_rows = np.vstack(g0_rows), np.vstack(fin_rows)
    oos0_eps, oos1_eps = np.concatenate(oos0_eps), np.concatenate(oos1_eps)
    lyap_inputs, rnn_periods = np.concatenate(lyap_inputs), np.concatenate(rnn_periods)
    g0_eps, best_eps = np.vstack(g0_eps), np.vstack(best_eps)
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
        "traces0": traces0,
        "lyapunov": {k: np.array(v) for k, v in lyap.items()},
        "oos0_eps": oos0_eps,
        "oos1_eps": oos1_eps,
        "lyap_inputs": lyap_inputs,
        "rnn_periods": rnn_periods,
        "k_evolved": k_evolved,
        "events0": np.array(events0),
        "events1": np.array(events1),
    }


REGISTRY = load_registry(Path(__file__).with_name("claims.toml"))
LYAP_KEYS = ("generation0_frozen", "generation0_learned", "evolved_frozen", "evolved_learned")


def _per_moved(eps: np.ndarray, col: dict[str, int]) -> np.ndarray:
    """Away steps per step moved, per episode (episodes in which no robot moved left out)."""
    moved = eps[:, col["steps_moved"]]
    keep = moved > 0
    return eps[keep, col["away"]] / moved[keep]


def _fitness(data: dict[str, Any]) -> dict[str, Any]:
    """Per seed the curves' first and last best and average; the final and generation-0
    populations re-tested (each individual's mean fitness, pooled over seeds)."""
    best, mean, col = data["curves_best"], data["curves_mean"], data["col"]
    config0 = data["runs"][0][0]
    rounds = len(best[0]) - 1
    per_round = max(1, int(round(config0.run.population * config0.algorithm.replace_fraction)))
    return {
        "rounds": rounds,
        "offspring": rounds * per_round,
        "best.first": best[:, 0],
        "best.last": best[:, -1],
        "mean.first": mean[:, 0],
        "mean.last": mean[:, -1],
        "rise.best": best[:, -1] - best[:, 0],
        "rise.mean": mean[:, -1] - mean[:, 0],
        "retest.fitness.final_population": data["fin_rows"][:, col["fitness"]],
        "retest.fitness.generation0": data["g0_rows"][:, col["fitness"]],
    }


def _team(data: dict[str, Any]) -> dict[str, Any]:
    """Per test episode, generation 0 against the evolved best: the counts of eqs. 7 and 9,
    away steps per step moved, and what makes out-of-sight steps possible."""
    col, g0, best = data["col"], data["g0_eps"], data["best_eps"]
    w = data["runs"][0][1].world
    out: dict[str, Any] = {}
    for who, eps in (("generation0", g0), ("evolved", best)):
        for key in ("final_distance", "collisions", "out_of_sight", "away"):
            out[f"episodes.{key}.{who}"] = eps[:, col[key]]
        out[f"episodes.away_per_step_moved.{who}"] = _per_moved(eps, col)
        out[f"steps_moved.{who}"] = float(eps[:, col["steps_moved"]].mean())
    return {
        **out,
        "final_population_away": float(data["fin_rows"][:, col["away"]].mean()),
        "away_range": w.away_range,
        "s_saturation": w.s_saturation,
        "sight_range": w.sight_range,
        "table_rows_above_robots": [w.table_gap + 1, w.table_gap + w.start_rows],
        "robots_starting_out_of_sight": float(
            np.concatenate([data["oos0_eps"], data["oos1_eps"]]).mean()
        ),
    }


def _som(data: dict[str, Any]) -> dict[str, Any]:
    """Per episode, the share of robot 0's inputs with a Fig. 10-like event; how many inputs
    settle before the cap; what the RNN's pattern does with frozen weights."""
    brain, e0, e1 = data["runs"][0][1].brain, data["events0"], data["events1"]
    its = np.concatenate([tr["iterations"].ravel() for tr in data["traces"]])
    periods = data["rnn_periods"]
    return {
        "hold_iterations_k": brain.settle_iterations,
        "event_rate.evolved": e1.ravel(),
        "event_rate.generation0": e0.ravel(),
        "event_rate.evolved_per_seed": e1.mean(axis=1),
        "event_rate.generation0_per_seed": e0.mean(axis=1),
        "seeds_with_events_evolved": int(np.sum(e1.max(axis=1) > 0)),
        "settled_fraction_evolved": float(np.mean(its < brain.max_iterations)),
        "cap": brain.max_iterations,
        "rnn_pattern_fixed_fraction": float(np.mean(periods == 1)),
        "rnn_pattern_periodic_fraction": float(np.mean(periods >= 2)),
        "rnn_pattern_aperiodic_fraction": float(np.mean(periods == 0)),
    }


def measurements(data: dict[str, Any]) -> dict[str, Any]:
    """Every named measurement the registry's claims read (``collect``'s data; names:
    ``claims.toml``)."""
    return {**_fitness(data), **_team(data), **_som(data)}


def check_claims(data: dict[str, Any]) -> list[Claim]:
    """The registry's verdicts on :func:`measurements`, read under the run's variant."""
    reading = data["info"].get("variant") or "paper"
    claims, _ = judge(REGISTRY, measurements(data), reading=reading)
    return claims


def lyapunov_measurement(data: dict[str, Any]) -> list[dict[str, Any]]:
    """What is measured but not claimed by the paper: the largest Lyapunov exponent of the
    recurrent layer (per RNN iteration) before and after evolution, with the genome's
    initial (frozen) weights and with the weights after one episode of eq. 3 (learned)."""
    lyap = data["lyapunov"]
    rng = seeding.generator(data["seed_base"], seeding.ACTIVE, 0x545250)  # bootstrap draws only
    measured: dict[str, Any] = {}
    for key in LYAP_KEYS:
        v = lyap[key]
        ci = bootstrap_ci(v, rng)
        measured[key] = {
            "per_seed": v.tolist(),
            "mean": float(v.mean()),
            "ci95": [ci["low"], ci["high"]],
            "seeds_positive": int(np.sum(v > 0)),
        }
    measured["evolved_frozen_fraction_inputs_positive"] = float(np.mean(data["lyap_inputs"] > 0))
    measured["log_k_evolved"] = np.log(data["k_evolved"]).tolist()
    return [
        {
            "id": "rnn-lyapunov",
            "what": "Largest Lyapunov exponent of the recurrent layer, per RNN iteration "
            "(positive: chaotic), before and after evolution, with frozen initial weights and "
            "with the weights after one episode of Hebbian learning. The paper states no such "
            "number; a measurement, not a claim.",
            "measured": measured,
            "note": "mean over constant inputs from the evolved team's test episode (every "
            "6th step; generation 0: its first two, 10 individuals per seed); the floor is "
            "log k, reached when every neuron saturates",
        }
    ]

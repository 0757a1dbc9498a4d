"""The Capi & Doya claims, measured: re-measured controllers, visits, memory codes, and the
six checks built on them.

Everything here is computed from the run directories and fresh, deterministic episodes
(episode seeds at generation ``seeding.TEST_GENERATION``, never seen by evolution), so a
report can be rebuilt without re-running evolution and always gives the same numbers.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ...config import Config, config_from_dict
from ...runs import RunDir, load_run_config
from ...seeding import held_out_seeds
from ...tasks import build_problem
from ...worlds.foraging import episode_stats
from ..claims import ALPHA, Claim, mann_whitney_greater, nanmean
from .archive_claims import archive_changing_claims, archive_search
from .readings import BRAINS, t_rise
from .state_codes import memory_code_accuracy, seq_pos, state_goal_accuracy

__all__ = ["BRAINS", "collect", "check_claims", "memory_code_accuracy", "t_rise"]

HARDWARE_PERIOD = 0.09  # s, the Cyber Rodent's sensing-to-motor period (sec. 5)
MEMORY_ACCURACY_MIN = 0.8  # memory-encodes-goal: the median accuracy its rule asks


def _mean_stats(rows: list[dict[str, float]]) -> dict[str, float]:
    """Means over episodes; a statistic undefined in every episode (NaN) stays NaN."""
    out = {}
    for k in rows[0]:
        v = np.array([r[k] for r in rows], dtype=np.float64)
        out[k] = float(v[~np.isnan(v)].mean()) if np.any(~np.isnan(v)) else float("nan")
    out["fitness_sd"] = float(np.std([r["fitness"] for r in rows]))
    return out


def _variant(config: Config, **world: Any) -> Config:
    data = config.to_dict()
    data["world"] = {**data["world"], **world}
    return config_from_dict(data, name=config.name)


def collect(out_dir: Path, arms: tuple, seeds: list[int], *, episodes: int) -> dict[str, Any]:
    """Per arm and seed: curves, best genome, re-measured stats (50 and 90 ms), traces."""
    runs: dict[str, list[dict[str, Any]]] = {}
    policy_cache: dict[tuple, dict[str, float]] = {}
    for arm in arms:
        runs[arm.id] = []
        for s in seeds:
            rd = RunDir(out_dir / "runs" / f"{arm.id}-seed{s}")
            if not rd.best_path.is_file():
                continue
            config = load_run_config(rd)
            problem = build_problem(config.problem_spec())
            best = rd.best()
            genome = np.array(best["genome"], dtype=np.float64)
            ts = held_out_seeds(s, episodes)
            traces = problem.traces(genome, ts)
            for tr in traces:
                tr["seq_pos"] = seq_pos(tr)
            per_episode = [episode_stats(tr) for tr in traces]
            stats = _mean_stats(per_episode)
            stats.update(_pooled(per_episode))
            slow = build_problem(_variant(config, control_period=HARDWARE_PERIOD).problem_spec())
            slow_stats = _mean_stats([episode_stats(tr) for tr in slow.traces(genome, ts)])
            bounds = _policy_bounds(problem, ts, policy_cache)
            runs[arm.id].append(
                {
                    "seed": s,
                    "metrics": rd.metrics(),
                    "genome": genome,
                    "best": best,
                    "config": config,
                    "problem": problem,
                    "traces": traces,
                    "stats": stats,
                    "stats_90ms": slow_stats,
                    "policies": bounds,
                }
            )
    return {"arms": {a.id: a for a in arms}, "runs": runs, "episodes": episodes,
            "seeds": list(seeds)}  # fmt: skip


def _policy_bounds(problem: Any, seeds: np.ndarray, cache: dict) -> dict[str, float]:
    """The scripted and idle policies' mean fitness on ``seeds``: they never read the brain,
    so the arms of one world and seed share them (computed once, a third of the rollouts)."""
    key = (problem.consts, problem.landmarks.tobytes(), np.asarray(seeds).tobytes())
    if key not in cache:
        cache[key] = {
            pol: float(problem.evaluate_policy(pol, seeds).mean()) for pol in ("scripted", "idle")
        }
    return cache[key]


def _pooled(rows: list[dict[str, float]]) -> dict[str, float]:
    """Over all test episodes together: in-order visits / all visits (``in_order_fraction``
    is the mean of per-episode fractions, an episode without visits counting 0), and the
    nest alternation over all departures (not a mean of per-episode shares)."""
    ok = sum(r["correct_visits"] for r in rows)
    bad = sum(r["wrong_visits"] for r in rows)
    changes = sum(r.get("swap_changes", 0) for r in rows)
    right = sum(r.get("swap_right", 0) for r in rows)
    return {
        "in_order_fraction_pooled": ok / max(ok + bad, 1),
        # of the swaps while the goal was food or water, those whose first visit was the goal
        "swap_first_visit": right / changes if changes else float("nan"),
    }


def remeasured(data: dict[str, Any]) -> list[dict[str, Any]]:
    """One entry per run: its reported genome re-measured on the test episodes, and the
    episodes its search spent (evaluations x episodes each, plus the selection's)."""
    out = []
    for arm, runs in data["runs"].items():
        for r in runs:
            st, ev = r["stats"], r["config"].evaluation
            spent = int(r["metrics"]["evaluations"][-1]) * ev.episodes
            if "selection" in r["best"]:
                sel = r["best"]["selection"]
                spent += sel["candidates"] * sel["episodes"]
            if "portfolio" in r["best"]:  # every member search's episodes
                spent = int(r["best"]["portfolio"]["episodes"])
            out.append({
                "arm": arm,
                "seed": r["seed"],
                "fitness": st["fitness"],
                "in_order_visits": st["correct_visits"],
                "wrong_visits": st["wrong_visits"],
                "in_order_fraction": st["in_order_fraction"],
                "in_order_fraction_pooled": st["in_order_fraction_pooled"],
                "nest_alternation": st["nest_alternation"],
                "swap_first_visit": st["swap_first_visit"],
                "cycles": st["cycles"],
                "episodes": spent,
                "test_episodes": data["episodes"],
                **state_goal_accuracy(r["traces"]),
                **({"search": r["best"]["portfolio"]["chosen"]} if "portfolio" in r["best"]
                   else {}),
            })  # fmt: skip
    return out


def _final(runs: list[dict[str, Any]], column: str = "mean") -> np.ndarray:
    return np.array([r["metrics"][column][-1] for r in runs])


def _stat(runs: list[dict[str, Any]], key: str, which: str = "stats") -> np.ndarray:
    return np.array([r[which][key] for r in runs])


def check_claims(data: dict[str, Any]) -> list[Claim]:
    """The six claims; a claim whose arms were not run (``--arms``), or have seeds not yet
    finished (a reproduction in progress, or an archive of one: a verdict on some of the
    seeds would read as the reproduction's), is left out and named in
    ``data["not_measured"]``."""
    R = data["runs"]
    want = len(data.get("seeds") or [0])
    out: list[Claim] = []
    data["not_measured"] = []

    changing = tuple(f"changing-{b}" for b in BRAINS)
    if _have(R, changing, want) and archive_search(R, changing):
        out += archive_changing_claims(R)
    elif _have(R, changing, want):
        # 1. changing environment: final average fitness LRNN > GRNN > FFNN (Fig. 6)
        f, g, lr = (_final(R[f"changing-{b}"]) for b in BRAINS)
        lg, gf = mann_whitney_greater(lr, g), mann_whitney_greater(g, f)
        re_f, re_g, re_l = (_stat(R[f"changing-{b}"], "fitness") for b in BRAINS)
        out.append(
            Claim(
                "changing-order",
                "Changing environment: final average fitness LRNN > GRNN > "
                "FFNN (Fig. 6, sec. 4.2).",
                {
                    "final_mean_fitness": {
                        "ffnn": f.tolist(),
                        "grnn": g.tolist(),
                        "lrnn": lr.tolist(),
                    },
                    "lrnn_gt_grnn": lg,
                    "grnn_gt_ffnn": gf,
                    "best_remeasured_mean": {
                        "ffnn": float(re_f.mean()),
                        "grnn": float(re_g.mean()),
                        "lrnn": float(re_l.mean()),
                    },
                },
                bool(lg["p_greater"] < ALPHA and gf["p_greater"] < ALPHA),
                "population-mean fitness at the last generation, one value per seed; one-sided "
                f"Mann-Whitney U, both p < {ALPHA}",
            )
        )

    if not _have(R, changing, want):
        data["not_measured"] += ["changing-order", "convergence"]

    if _have(R, changing, want) and not archive_search(R, changing):
        # 2. FFNN rises fastest (converges within ~20 generations); LRNN slowest but ends best;
        #    the GA converges after about 80 generations
        t90 = {
            b: [
                t_rise(r["metrics"]["mean"], r["metrics"]["generation"]) for r in R[f"changing-{b}"]
            ]
            for b in BRAINS
        }
        med = {b: float(np.median(v)) for b, v in t90.items()}
        late = []
        for b in BRAINS:
            for r in R[f"changing-{b}"]:
                m, gen = r["metrics"]["mean"], r["metrics"]["generation"]
                rise = max(m[-1] - m[0], 1e-9)
                late.append(float((m[-1] - m[gen >= 0.8 * gen[-1]][0]) / rise))
        ends_best = bool(lr.mean() > max(f.mean(), g.mean()))
        passed = (
            med["ffnn"] <= 0.2 * _last_gen(R) + 1e-9
            and med["lrnn"] > med["ffnn"]
            and ends_best
            and float(np.median(late)) < 0.15
        )
        out.append(
            Claim(
                "convergence",
                "FFNN's average fitness rises fastest and converges within about 20 generations; "
                "LRNN rises slowest but ends best; the GA converges after about 80 generations "
                "(sec. 4.2).",
                {
                    "t90_generation": t90,
                    "t90_median": med,
                    "lrnn_ends_best": ends_best,
                    "share_of_rise_after_80pct_of_run": float(np.median(late)),
                },
                bool(passed),
                "t90: first generation where the population mean has covered 90 % of its rise; "
                "passes when median t90 of FFNN <= 20 % of the run, LRNN's is later, LRNN ends "
                "highest and less than 15 % of the rise comes in the last 20 % of generations",
            )
        )

    if _have(R, tuple(f"fixed-{b}" for b in BRAINS), want):
        # 3. fixed environment: FFNN fairly well; GRNN and LRNN follow the sequence
        fx = {b: R[f"fixed-{b}"] for b in BRAINS}
        meas = {
            b: {
                "fitness": float(_stat(v, "fitness").mean()),
                "correct_visits": float(_stat(v, "correct_visits").mean()),
                "in_order_fraction": float(_stat(v, "in_order_fraction").mean()),
                "nest_alternation": nanmean(_stat(v, "nest_alternation")),
                "seeds_in_order_ge_0.8": int(np.sum(_stat(v, "in_order_fraction") >= 0.8)),
            }
            for b, v in fx.items()
        }
        passed = (
            meas["ffnn"]["fitness"] > 0
            and meas["ffnn"]["correct_visits"] >= 4
            and all(
                meas[b]["in_order_fraction"] >= 0.8 and meas[b]["correct_visits"] >= 4
                for b in ("grnn", "lrnn")
            )
        )
        out.append(
            Claim(
                "fixed-environment",
                "Fixed environment: FFNN performs fairly well; GRNN and LRNN follow the sequence "
                "(sec. 4.1).",
                meas,
                bool(passed),
                "best controller of each seed on fresh episodes; passes when "
                "FFNN's fitness > 0 with "
                ">= 4 in-order visits per episode and GRNN and LRNN make >= 4 in-order visits with "
                ">= 80 % of their visits in order",
            )
        )

    else:
        data["not_measured"].append("fixed-environment")

    if _have(R, ("changing-lrnn",), want):
        # 4. LRNN memory encodes the next goal (Fig. 8)
        per_seed = [memory_code_accuracy(r["traces"]) for r in R["changing-lrnn"]]
        phase = [memory_code_accuracy(r["traces"], key="phase") for r in R["changing-lrnn"]]
        acc = np.array([p["accuracy"] for p in per_seed])
        base = np.array([p["baseline"] for p in per_seed])
        out.append(
            Claim(
                "memory-encodes-goal",
                "The LRNN's memory units encode the next goal: the memory state predicts the next "
                "target (Fig. 8).",
                {
                    "accuracy": acc.tolist(),
                    "baseline": base.tolist(),
                    "median_accuracy": float(np.median(acc)),
                    "median_baseline": float(np.median(base)),
                    "cycle_position_accuracy": [p["accuracy"] for p in phase],
                },
                bool(np.median(acc) >= MEMORY_ACCURACY_MIN and np.median(acc - base) >= 0.2),
                "memory pattern -> next target lookup table, cross-fitted over halves of the test "
                f"episodes; passes when the median accuracy >= {MEMORY_ACCURACY_MIN} and beats "
                "always-the-commonest "
                "target by >= 0.2",
            )
        )

    else:
        data["not_measured"].append("memory-encodes-goal")

    if _have(R, tuple(f"2tactile-{b}" for b in BRAINS), want):
        # 5. 2 tactile units, no nest reward: LRNN still completes the sequence; FFNN, GRNN don't
        t = {b: R[f"2tactile-{b}"] for b in BRAINS}
        cycles = {b: float(np.median(_stat(v, "cycles"))) for b, v in t.items()}
        in_order = {b: float(_stat(v, "in_order_fraction").mean()) for b, v in t.items()}
        fin = {b: _stat(v, "fitness") for b, v in t.items()}
        lf, lg2 = (
            mann_whitney_greater(fin["lrnn"], fin["ffnn"]),
            mann_whitney_greater(fin["lrnn"], fin["grnn"]),
        )
        out.append(
            Claim(
                "two-tactile",
                "With 2 tactile units and no nest reward the LRNN still completes the sequence; "
                "FFNN and GRNN do not improve (sec. 4.2, end).",
                {
                    "median_cycles_per_episode": cycles,
                    "in_order_fraction": in_order,
                    "remeasured_fitness": {b: v.tolist() for b, v in fin.items()},
                    "lrnn_gt_ffnn": lf,
                    "lrnn_gt_grnn": lg2,
                },
                bool(
                    cycles["lrnn"] >= 1
                    and in_order["lrnn"] >= 0.8
                    and lf["p_greater"] < ALPHA
                    and lg2["p_greater"] < ALPHA
                ),
                "passes when the LRNN's median completed F-N-W-N cycles per "
                "episode >= 1 with >= 80 "
                "% of its visits in order (as 'follow the sequence' in fixed-environment), and its "
                "re-measured fitness beats FFNN's and GRNN's (one-sided "
                f"Mann-Whitney, p < {ALPHA}). "
                "Changed: the 80 % condition is new; a loop through the three landmarks, which "
                "makes 2 of every 3 visits in order, completes >= 1 cycle too, so cycles alone "
                "did not measure 'completes the sequence'",
            )
        )

    else:
        data["not_measured"].append("two-tactile")

    if _have(R, tuple(f"changing-{b}" for b in BRAINS), want):
        # 6. controllers evolved at 50 ms still perform at the hardware's 90 ms
        rows = {}
        for b in BRAINS:
            v = R[f"changing-{b}"]
            rows[b] = {
                "correct_visits_50ms": float(_stat(v, "correct_visits").mean()),
                "correct_visits_90ms": float(_stat(v, "correct_visits", "stats_90ms").mean()),
                "in_order_50ms": float(_stat(v, "in_order_fraction").mean()),
                "in_order_90ms": float(_stat(v, "in_order_fraction", "stats_90ms").mean()),
            }
        lr90 = rows["lrnn"]
        out.append(
            Claim(
                "hardware-90ms",
                "Controllers evolved at a 50 ms control period still perform the sequence at the "
                "hardware's 90 ms (sec. 5).",
                rows,
                bool(
                    lr90["correct_visits_90ms"] >= 0.5 * lr90["correct_visits_50ms"]
                    and lr90["correct_visits_90ms"] >= 4
                    and lr90["in_order_90ms"] >= 0.7
                ),
                "changing-environment controllers, same test episodes, "
                "control period 90 ms with the "
                "physics still at 10 ms; passes when the LRNN keeps >= half its in-order visits, "
                ">= 4 per episode, with >= 70 % of visits in order",
            )
        )
    else:
        data["not_measured"].append("hardware-90ms")

    return [replace(c, deciding=DECIDING[c.id](c.measured)) for c in out]


def _p(d: dict[str, Any]) -> float:
    return d["p_greater"]


#: claim id -> the numbers that decide it, read from its measurements
DECIDING = {
    "changing-order": lambda m: {
        "p LRNN > GRNN": _p(m["lrnn_gt_grnn"]), "p GRNN > FFNN": _p(m["grnn_gt_ffnn"])},
    "convergence": lambda m: {
        "median t90" + (", share of the run" if "t90_share_of_run" in m else "")
        + " (ffnn, grnn, lrnn)": [m["t90_median"][b] for b in BRAINS],
        "LRNN ends best": m["lrnn_ends_best"]},
    "fixed-environment": lambda m: {
        "in-order fraction (ffnn, grnn, lrnn)": [m[b]["in_order_fraction"] for b in BRAINS],
        "in-order visits (ffnn, grnn, lrnn)": [m[b]["correct_visits"] for b in BRAINS]},
    "memory-encodes-goal": lambda m: {
        "median accuracy": m["median_accuracy"], "median baseline": m["median_baseline"]},
    "two-tactile": lambda m: {
        "LRNN median cycles, in-order fraction": [m["median_cycles_per_episode"]["lrnn"],
                                                  m["in_order_fraction"]["lrnn"]],
        "p LRNN > FFNN, > GRNN": [_p(m["lrnn_gt_ffnn"]), _p(m["lrnn_gt_grnn"])]},
    "hardware-90ms": lambda m: {
        "LRNN in-order visits 50 -> 90 ms": [m["lrnn"]["correct_visits_50ms"],
                                             m["lrnn"]["correct_visits_90ms"]],
        "LRNN in-order fraction at 90 ms": m["lrnn"]["in_order_90ms"]},
}  # fmt: skip


def _have(R: dict[str, list[dict[str, Any]]], arms: tuple[str, ...], want: int = 1) -> bool:
    """Whether every arm of ``arms`` has ``want`` finished runs (at least one)."""
    return all(len(R.get(a) or []) >= max(want, 1) for a in arms)


def _last_gen(R: dict[str, list[dict[str, Any]]]) -> float:
    for runs in R.values():
        if runs:
            return float(runs[0]["metrics"]["generation"][-1])
    return 100.0

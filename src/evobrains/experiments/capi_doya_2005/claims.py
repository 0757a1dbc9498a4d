"""The Capi & Doya claims, measured: re-measured controllers, visits, memory codes, and the
six checks built on them.

Everything here is computed from the run directories and fresh, deterministic episodes
(episode seeds at generation ``seeding.TEST_GENERATION``, never seen by evolution), so a
report can be rebuilt without re-running evolution and always gives the same numbers.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ...config import Config, config_from_dict
from ...runs import RunDir, load_run_config
from ...seeding import confirmation_seeds, held_out_seeds
from ...tasks import build_problem
from ...worlds.foraging import episode_stats
from ..claims import Claim
from ..verdicts import judge
from .bars import CONFIRM_EPISODES
from .qd_readings import archive_order_and_rise, archive_search
from .readings import BRAINS, ENVS, alternation, t_rise
from .registry import REGISTRY
from .state_codes import memory_code_accuracy, seq_pos, state_goal_accuracy

__all__ = [
    "BRAINS",
    "REGISTRY",
    "collect",
    "measurements",
    "check_claims",
    "memory_code_accuracy",
    "t_rise",
]

HARDWARE_PERIOD = 0.09  # s, the Cyber Rodent's sensing-to-motor period (sec. 5)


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


def collect(
    out_dir: Path,
    arms: tuple,
    seeds: list[int],
    *,
    episodes: int,
    confirm_episodes: int = CONFIRM_EPISODES,
) -> dict[str, Any]:
    """Per arm and seed: curves, best genome, re-measured stats (50 and 90 ms) and traces on
    the ``episodes`` test episodes, and the reported genome on ``confirm_episodes``
    confirmation episodes (``confirm``: never used to choose or tune anything)."""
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
            confirm = confirm_reading(problem, genome, confirmation_seeds(s, confirm_episodes))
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
                    "confirm": confirm,
                }
            )
    return {
        "arms": {a.id: a for a in arms},
        "runs": runs,
        "episodes": episodes,
        "seeds": list(seeds),
    }


def confirm_reading(problem: Any, genome: np.ndarray, seeds: np.ndarray) -> dict[str, Any]:
    """A genome on ``seeds``: mean fitness, its standard error, the nest alternation over all
    departures, and per episode the fitness and the (departures, alternating departures)
    the alternation pools (for a bootstrap over episodes)."""
    f, c = problem.evaluate_visits(genome[None], seeds[None])
    f, c = f.reshape(-1), c.reshape(-1, c.shape[-1])
    return {
        "episodes": int(f.size),
        "fitness": float(f.mean()),
        "fitness_se": float(f.std() / np.sqrt(f.size)),
        "nest_alternation": alternation(c),
        "episode_fitness": f,
        "episode_departures": c[:, 2:4].astype(np.float64),
    }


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
            out.append(
                {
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
                    **(
                        {"search": r["best"]["portfolio"]["chosen"]}
                        if "portfolio" in r["best"]
                        else {}
                    ),
                }
            )
    return out


def _final(runs: list[dict[str, Any]], column: str = "mean") -> np.ndarray:
    return np.array([r["metrics"][column][-1] for r in runs])


def _stat(runs: list[dict[str, Any]], key: str, which: str = "stats") -> np.ndarray:
    return np.array([r[which][key] for r in runs])


def _per_brain(env: str, b: str, runs: list[dict[str, Any]]) -> dict[str, Any]:
    """The named per-seed measurements of one arm (``claims.toml`` reads them)."""
    visits_50 = _stat(runs, "correct_visits")
    visits_90 = _stat(runs, "correct_visits", "stats_90ms")
    out = {
        f"{env}.test_fitness.{b}": _stat(runs, "fitness"),
        f"{env}.in_order_visits.{b}": visits_50,
        f"{env}.in_order_fraction.{b}": _stat(runs, "in_order_fraction"),
        f"{env}.cycles.{b}": _stat(runs, "cycles"),
        f"{env}.reported_fitness.{b}": np.array([r["confirm"]["fitness"] for r in runs]),
        f"{env}.reported_alternation.{b}": np.array(
            [r["confirm"]["nest_alternation"] for r in runs]
        ),
        f"{env}.in_order_visits_90ms.{b}": visits_90,
        f"{env}.in_order_fraction_90ms.{b}": _stat(runs, "in_order_fraction", "stats_90ms"),
        f"{env}.visits_kept_90ms.{b}": float(visits_90.mean() / max(visits_50.mean(), 1e-9)),
    }
    if b == "lrnn":
        codes = [memory_code_accuracy(r["traces"]) for r in runs]
        acc = np.array([p["accuracy"] for p in codes])
        out[f"{env}.memory_accuracy.{b}"] = acc
        out[f"{env}.memory_gain.{b}"] = acc - np.array([p["baseline"] for p in codes])
    return out


def _order_and_rise(R: dict[str, list[dict[str, Any]]], archive: bool) -> dict[str, Any]:
    """changing.order_fitness and the rise times (the claims' readings, ``claims.toml``)."""
    runs = {b: R[f"changing-{b}"] for b in BRAINS}
    if archive:
        return archive_order_and_rise(runs)
    out = {f"changing.order_fitness.{b}": _final(v) for b, v in runs.items()}
    late = []
    for b, v in runs.items():
        shares = [
            t_rise(r["metrics"]["mean"], r["metrics"]["generation"])
            / max(float(r["metrics"]["generation"][-1]), 1.0)
            for r in v
        ]
        out[f"changing.t90_share_median.{b}"] = float(np.median(shares))
        for r in v:
            m, gen = r["metrics"]["mean"], r["metrics"]["generation"]
            late.append(float((m[-1] - m[gen >= 0.8 * gen[-1]][0]) / max(m[-1] - m[0], 1e-9)))
    out["changing.late_rise_share_median"] = float(np.median(late))
    return out


def measurements(data: dict[str, Any]) -> dict[str, Any]:
    """Every named measurement the registry's claims read, for the arms whose seeds have all
    finished (a reproduction in progress, or an archive of one, measures no arm on some of
    its seeds: a verdict on them would read as the reproduction's)."""
    R = data["runs"]
    want = max(len(data.get("seeds") or [0]), 1)
    done = {a for a, runs in R.items() if len(runs) >= want}
    out: dict[str, Any] = {}
    for env in ENVS:
        for b in BRAINS:
            if f"{env}-{b}" in done:
                out.update(_per_brain(env, b, R[f"{env}-{b}"]))
    changing = tuple(f"changing-{b}" for b in BRAINS)
    if set(changing) <= done:
        out.update(_order_and_rise(R, archive_search(R, changing)))
    return out


def check_claims(data: dict[str, Any]) -> list[Claim]:
    """The registry's verdicts on :func:`measurements`; a claim whose arms were not run
    (``--arms``) or not finished is named in ``data["not_measured"]``."""
    R = data["runs"]
    arms = tuple(a for a in R if R[a])
    reading = "archive" if arms and archive_search(R, arms) else "population"
    claims, data["not_measured"] = judge(REGISTRY, measurements(data), reading=reading)
    return claims


def _have(R: dict[str, list[dict[str, Any]]], arms: tuple[str, ...], want: int = 1) -> bool:
    """Whether every arm of ``arms`` has ``want`` finished runs (at least one)."""
    return all(len(R.get(a) or []) >= max(want, 1) for a in arms)


def _last_gen(R: dict[str, list[dict[str, Any]]]) -> float:
    for runs in R.values():
        if runs:
            return float(runs[0]["metrics"]["generation"][-1])
    return 100.0

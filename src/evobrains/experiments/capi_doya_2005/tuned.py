"""The certificates tuned with every weight free: a fifth level, what each brain reaches on a
layout from its best construction when CMA-ES may move all its connection weights.

The built certificates (:mod:`.certificates`) are lower bounds of what a brain can represent,
and loose ones where a construction is cramped (the FFNN's memoryless rules, the GRNN's five
units). Tuning closes part of that gap for every brain on the same footing: from the best of
the brain's constructions on the layout's tuning episodes (for the LRNN also its
motor-gain-tuned certificate, :func:`.levels.layout_ceilings`), :class:`~evobrains.evolution.
cma_es.CmaEs` moves the weight segments of :data:`FREE` (the structure, initial states and
unit counts stay) inside their bounds to maximise the mean fitness on :data:`TUNE_EPISODES`
*tuning* episodes of the layout, after the :data:`~.pose_memory.DISTIL_EPISODES` the FFNN's
distillation fitted on, once from each first step of :data:`SIGMAS`, the better kept. The
result is measured on the run's test episodes. It never scores below its start on the tuning
episodes (CMA-ES does not score its start; the start is kept when no child beat it). Still a
lower bound: what 150 iterations of 24 find.

Each row lands in ``tuned.json`` with its genome; a report built again reuses a row whose
start and settings are unchanged (the tuning is deterministic), so the minutes it costs are
spent once.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ...evolution.cma_es import CmaEs
from ...runs.atomic import atomic_write_json
from ...runs.progress import Progress
from ...seeding import TUNING, generator, held_out_seeds
from ..archive import merged_rows, read_rows
from ..claims import nanmean
from .certificates import MotorGains, certificates_for, lrnn_certificate
from .levels import (
    BRAINS,
    ENVS,
    _choice_seeds,
    _mean_fitness,
    cached_ceilings,
    env_problem,
)
from .readings import alternation
from .row_cache import digest, reused

__all__ = [
    "FREE",
    "tune_certificate",
    "tuned_certificates",
    "read_tuned",
    "tuned_levels",
    "add_level",
]

#: the segments tuning may move: every connection weight and threshold; not the unit counts,
#: the LRNN's connection switches, nor the initial states
FREE = {
    "ffnn": ("w_ih", "w_ho"),
    "grnn": ("w_ih", "w_ho", "w_ch"),
    "lrnn": ("w_ih", "w_ho", "w_im", "mem_self", "mem_lateral", "w_mh", "thresh"),
}
TUNE_EPISODES = 40
ITERATIONS = 150
POPULATION = 24
#: CMA-ES's first steps, shares of each weight's range (1.0 and 0.3 of [-10, 10]); each layout
#: is tuned from each and keeps the better on the tuning episodes. One step does not serve
#: every construction: on layout 0's tuning episodes (changing world) 0.05 took the FFNN's
#: pose memory from 10.1 to 16.4 and left the GRNN's own at 14.5 (no child beat it), 0.015
#: gave 13.1 and 15.9
SIGMAS = (0.05, 0.015)


def tune_certificate(pr: Any, brain: str, start: np.ndarray, seeds: np.ndarray,
                     rng: np.random.Generator, *, iterations: int = ITERATIONS,
                     population: int = POPULATION,
                     sigma0: float = SIGMAS[0]) -> tuple[np.ndarray, float, float]:  # fmt: skip
    """``start`` with :data:`FREE`'s segments tuned on ``seeds`` (tuning episodes):
    (genome, the start's mean fitness there, the genome's)."""
    lay = pr.layout
    free = np.concatenate([np.arange(lay.size)[lay.slice(n)] for n in FREE[brain]])
    score = _mean_fitness(pr, seeds)
    es = CmaEs(start[free], lay.low[free], lay.high[free], sigma0=sigma0,
               population=population, rng=rng)  # fmt: skip
    for _ in range(iterations):
        x = es.ask()
        g = np.repeat(start[None], len(x), axis=0)
        g[:, free] = x
        es.tell(x, score(g))
    s0 = float(score(start[None])[0])
    if es.best is None or es.best_fitness <= s0:
        return start.copy(), s0, s0
    best = start.copy()
    best[free] = es.best
    return best, s0, float(es.best_fitness)


def _starts(brain: str, pr: Any, gains: list[float] | None) -> dict[str, np.ndarray]:
    out = dict(certificates_for(brain, pr.landmarks, pr.world.n_inputs))
    if gains is not None:
        out["own, gains tuned"] = lrnn_certificate(pr.world.n_inputs, MotorGains(*gains))
    return out


def read_tuned(out_dir: str | Path) -> list[dict[str, Any]]:
    """``tuned.json``'s rows ([] when there is none yet); a file that is not one is a
    ``ConfigError`` (the CLI: one line, exit 2)."""
    return read_rows(Path(out_dir) / "tuned.json", "tuned certificates")


def tuned_certificates(seeds: list[int], envs: tuple[str, ...], episodes: int, *,
                       ceilings: list[dict[str, Any]] | None = None,
                       cached: list[dict[str, Any]] | None = None,
                       iterations: int = ITERATIONS, population: int = POPULATION,
                       sigmas: tuple[float, ...] = SIGMAS,
                       progress: Any = None) -> list[dict[str, Any]]:  # fmt: skip
    """One row per environment of ``envs``, brain and seed: the tuned certificate's test
    fitness (``episodes`` test episodes of the seed) and nest alternation, its start, and the
    tuning scores. ``ceilings``: the LRNN's gain-tuned certificates, one more start;
    ``cached``: rows of an earlier build, reused when their settings and start match;
    ``progress``: called with each row as it comes (a reused one too)."""
    gains = {(c["arm"], int(c["seed"])): c["gains"] for c in ceilings or []}
    out = []
    for ei, env in enumerate(ENVS):
        if env not in envs:
            continue
        for bi, brain in enumerate(BRAINS):
            arm = f"{env}-{brain}"
            for s in seeds:
                pr = env_problem(env, brain, seed=s)
                tune = _choice_seeds(s, TUNE_EPISODES)
                starts = _starts(brain, pr, gains.get((arm, s)) if brain == "lrnn" else None)
                names = list(starts)
                f0 = _mean_fitness(pr, tune)(np.stack([starts[n] for n in names]))
                name = names[int(np.argmax(f0))]
                key = {"start": name, "start_digest": digest(starts[name]),
                       "iterations": iterations, "population": population, "sigmas": list(sigmas),
                       "episodes": episodes}  # fmt: skip
                prev = reused(cached, arm, s, key)
                if prev is not None:
                    out.append(prev)
                    if progress is not None:
                        progress(prev)
                    continue
                tries = [
                    tune_certificate(pr, brain, starts[name], tune,
                                     generator(s, TUNING, ei, bi + 1, k), iterations=iterations,
                                     population=population, sigma0=sigma)
                    for k, sigma in enumerate(sigmas)
                ]  # fmt: skip
                k = int(np.argmax([t[2] for t in tries]))
                g, s0, st = tries[k]
                test = held_out_seeds(s, episodes)
                f, c = pr.evaluate_visits(np.repeat(g[None], episodes, axis=0), test[:, None])
                out.append({"arm": arm, "seed": int(s), **key, "tuning_start": s0,
                            "tuning": st, "sigma0": sigmas[k], "fitness": float(f.mean()),
                            "nest_alternation": alternation(c),
                            "genome": [float(v) for v in g]})  # fmt: skip
                if progress is not None:
                    progress(out[-1])
    return out


def tuned_levels(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """{arm: {"fitness", "nest_alternation", "seeds"}}: the tuned level of each arm, mean
    over its layouts (the levels table's ``tuned`` column)."""
    out: dict[str, dict[str, Any]] = {}
    for arm in dict.fromkeys(r["arm"] for r in rows):
        mine = [r for r in rows if r["arm"] == arm]
        out[arm] = {
            "fitness": float(np.mean([r["fitness"] for r in mine])),
            "nest_alternation": nanmean([r["nest_alternation"] for r in mine]),
            "seeds": len(mine),
        }
    return out


def add_level(out_dir: Path, info: dict[str, Any], data: dict[str, Any],
              progress: bool = False) -> None:  # fmt: skip
    """A strong report's tuned level: the certificates tuned for the environments of the arms
    run (``info``: the reproduction's arguments), written to ``tuned.json`` (rows there
    reused; rows of other environments kept), added to ``data["levels"]`` and
    ``data["level_names"]`` after the built certificate."""
    cached = read_tuned(out_dir)
    # an environment whose arms are not run yet shows its level too once tuned.json holds
    # every row of it (tuned ahead of the runs): reusing costs seconds, tuning hours
    held = {(r["arm"], int(r["seed"])) for r in cached}
    envs = tuple(e for e in ENVS if any(a.startswith(f"{e}-") for a in info["arms"])
                 or all((f"{e}-{b}", s) in held for b in BRAINS
                        for s in info["seeds"]))  # fmt: skip
    quick = {"iterations": 3, "population": 6} if info["quick"] else {}
    # the LRNN's gain-tuned certificate is one of its starts on every layout, run or not (a
    # property of the layout: deterministic, seconds a layout), so the level does not
    # depend on which arms were run
    have = {(c["arm"], c["seed"]) for c in data["ceilings"]}
    more = [{"arm": f"{e}-lrnn", "seed": s} for e in envs for s in info["seeds"]
            if (f"{e}-lrnn", s) not in have]  # fmt: skip
    ceilings = data["ceilings"] + cached_ceilings(
        out_dir, more, data["episodes"], iterations=4 if info["quick"] else 25
    )
    total = len(envs) * len(BRAINS) * len(info["seeds"])  # minutes each, unless reused
    with Progress(total, "tuning certificates", mode="auto" if progress else "quiet",
                  every_s=0.0, unit="layout") as bar:  # fmt: skip
        data["tuned"] = tuned_certificates(
            info["seeds"], envs, data["episodes"], ceilings=ceilings, cached=cached,
            progress=lambda row: bar.update(arm=row["arm"]), **quick,
        )  # fmt: skip
    atomic_write_json(out_dir / "tuned.json", merged_rows(data["tuned"], cached))
    for arm, level in tuned_levels(data["tuned"]).items():
        data["levels"][arm]["tuned"] = level
    names = data["level_names"]
    data["level_names"] = {"certificate": names["certificate"],
                           "tuned": "certificate (tuned)",
                           **{k: v for k, v in names.items() if k != "certificate"}}  # fmt: skip

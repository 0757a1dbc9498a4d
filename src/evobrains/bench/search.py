"""Whole-search throughput: episodes per second of real generations through the run
machinery (ask/tell, evaluation, bookkeeping, metrics, checkpoints), against the kernel alone
on the same number of episodes.

``run(json=False, quick=False) -> dict`` is what ``evobrains bench`` calls. Two searches:

* ``paper_ga``: preset ``foraging-lrnn-changing``, GAOT's GA, population 500, one episode per
  evaluation, lazy (only new rows are evaluated);
* ``strong_search``: preset ``foraging-lrnn-changing-strong``, MAP-Elites, 500 rows of 3
  episodes a generation with behaviour descriptors, and the held-out selection at the end.

For each: ``episodes`` the run evaluated (selection included), ``wall_s``, ``episodes_per_s``,
``kernel_episodes_per_s`` (the same episodes of random genomes through the problem's
``evaluate``/``evaluate_descriptors`` in one call, the same threads) and ``overhead``: the
share of the search's wall time spent outside the kernel, ``1 - kernel time / wall``.

``overhead`` counts two costs together, which ``kernel_calls_s`` (the wall time of the
search's own calls of the compiled rollout, timed around each call) separates:
``outside_kernel_calls`` (``1 - kernel_calls_s / wall``: Python, the operators, bookkeeping,
checkpoints; ``outside_ms_per_generation`` the same time a generation, which moves less with
the kernel's speed) and ``small_batch_cost`` (``(kernel_calls_s - kernel time) / wall``: what the
search's batches of a few dozen rows cost beyond the same episodes in one batch).

``paper_ga`` also holds ``cycle_ms``: GAOT's ask/tell alone, milliseconds a generation with
random fitness and no episodes (:func:`gaot_cycle_ms`), ``compiled`` (the run's cycle) and
``python`` (its reference, the same numbers): what the GA's own arithmetic costs.
"""

from __future__ import annotations

import json as _json
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from .. import seeding
from ..config import load_config
from ..evolution import GaotGA
from ..runs.runner import run_experiment
from ..tasks import build_problem
from ..worlds.foraging import problem as foraging_problem

__all__ = ["run", "SEARCHES", "gaot_cycle_ms"]

# name -> (preset, overrides at full scale, overrides in quick mode)
SEARCHES: dict[str, tuple[str, tuple[str, ...], tuple[str, ...]]] = {
    "paper_ga": (
        "foraging-lrnn-changing",
        (),  # the paper's run as the reproduction runs it: 100 generations
        ("generations=3", "population=100"),
    ),  # fmt: skip
    "strong_search": (
        "foraging-lrnn-changing-strong",
        ("generations=4", "map_elites.initial=500"),
        (
            "generations=2",
            "population=100",
            "map_elites.initial=100",
            "evaluation.select_top=5",
            "evaluation.select_episodes=5",
        ),  # fmt: skip
    ),
}


def _kernel_time(problem: Any, episodes: int, descriptors: bool) -> float:
    """Seconds the problem's batched evaluation takes for ``episodes`` episodes of random
    genomes (one episode each: the per-episode cost does not depend on the genome)."""
    g = problem.layout.random(np.random.default_rng(0), episodes)
    seeds = np.arange(episodes, dtype=np.uint64)[:, None]
    fn = problem.evaluate_descriptors if descriptors else problem.evaluate
    fn(g[:2], seeds[:2])  # compiled (or loaded from the cache) before the clock starts
    t0 = time.perf_counter()
    fn(g, seeds)
    return time.perf_counter() - t0


def gaot_cycle_ms(layout: Any, params: Any, population: int, generations: int, *,
                  compiled: bool, warm: int = 3) -> float:  # fmt: skip
    """Milliseconds a generation of :class:`GaotGA`'s ask/tell alone (fitness from a
    generator of its own, no episodes), after ``warm`` cycles that load its kernels."""
    ga = GaotGA(layout, params, population=population, generations=generations,
                rng=seeding.generator(0), compiled=compiled)  # fmt: skip
    fit = np.random.default_rng(5)
    for _ in range(1 + warm):  # the initial population, then the warm cycles
        req = ga.ask()
        ga.tell(fit.normal(size=len(req.ids)))
    start = ga.generation
    t0 = time.perf_counter()
    while not ga.done:
        req = ga.ask()
        ga.tell(fit.normal(size=len(req.ids)))
    return (time.perf_counter() - t0) / max(1, ga.generation - start) * 1e3


@contextmanager
def _timed_rollouts() -> Iterator[list[float]]:
    """Seconds spent in the foraging world's compiled rollout while the block runs (the
    name ``ForagingProblem`` calls it by, in its module, rebound to a timing wrapper, and
    back)."""
    spent = [0.0]
    inner = foraging_problem.rollout

    def timed(*args: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return inner(*args)
        finally:
            spent[0] += time.perf_counter() - t0

    foraging_problem.rollout = timed
    try:
        yield spent
    finally:
        foraging_problem.rollout = inner


def measure(name: str, quick: bool = False, repeats: int | None = None) -> dict[str, Any]:
    """One search's figures from the fastest of ``repeats`` whole runs (5; quick: 1), the
    kernel alone the fastest of as many timings: the machine is shared, and a run's shares
    come from that one run, so they still add up."""
    preset, full, small = SEARCHES[name]
    repeats = repeats or (1 if quick else 5)
    cfg = load_config(preset, small if quick else full, seed=0)
    problem = build_problem(cfg.problem_spec(training=True))
    runs = []
    with tempfile.TemporaryDirectory(prefix="evobrains-bench-") as tmp:
        # the whole run once, outside the clock: each compiled function is loaded from
        # numba's cache (or compiled) when first called, 20-50 ms each, and some are called
        # only in the odd generation (GAOT's mid-cycle batches)
        run_experiment(cfg, Path(tmp) / "warm", progress="quiet")
        for k in range(repeats):
            with _timed_rollouts() as spent:
                t0 = time.perf_counter()
                res = run_experiment(cfg, Path(tmp) / f"run{k}", progress="quiet")
                runs.append((time.perf_counter() - t0, spent[0], res))
    wall, calls, res = min(runs, key=lambda r: r[0])
    ev = cfg.evaluation
    episodes = res.evaluations * ev.episodes + (ev.select_top * ev.select_episodes
                                                if ev.select_top else 0)  # fmt: skip
    kernel = min(_kernel_time(problem, episodes, descriptors=name == "strong_search")
                 for _ in range(repeats))  # fmt: skip
    extra: dict[str, Any] = {}
    if cfg.run.algorithm == "gaot":
        gens = max(cfg.run.generations, 10)  # a few cycles after the warm ones
        extra["cycle_ms"] = {}
        for kind in ("compiled", "python"):
            extra["cycle_ms"][kind] = gaot_cycle_ms(problem.layout, cfg.algorithm,
                                                    cfg.run.population, gens,
                                                    compiled=kind == "compiled")  # fmt: skip
    return {
        "preset": preset,
        "population": cfg.run.population,
        "generations": res.generations,
        "evaluations": res.evaluations,
        "episodes_per_evaluation": ev.episodes,
        "episodes": episodes,
        "wall_s": wall,
        "episodes_per_s": episodes / wall,
        "evaluations_per_s": res.evaluations / wall,
        "kernel_episodes_per_s": episodes / kernel,
        "overhead": max(0.0, 1.0 - kernel / wall),
        "kernel_calls_s": calls,
        "outside_kernel_calls": max(0.0, 1.0 - calls / wall),
        "small_batch_cost": max(0.0, (calls - kernel) / wall),
        "outside_ms_per_generation": 1e3 * (wall - calls) / max(1, res.generations),
        "repeats": repeats,
        **extra,
    }


def run(json: bool = False, quick: bool = False) -> dict[str, Any]:
    out = {name: measure(name, quick) for name in SEARCHES}
    if json:
        print(_json.dumps(out, indent=2))
    else:
        for name, r in out.items():
            print(
                f"search {name}: {r['episodes']} episodes in {r['wall_s']:.1f} s = "
                f"{r['episodes_per_s']:.0f} episodes/s (kernel alone "
                f"{r['kernel_episodes_per_s']:.0f}/s); outside the kernel "
                f"{100 * r['overhead']:.0f} % ({100 * r['outside_kernel_calls']:.0f} % outside "
                f"its kernel calls, {r['outside_ms_per_generation']:.2f} ms a generation; "
                f"{100 * r['small_batch_cost']:.0f} % its small batches)"
            )
            if "cycle_ms" in r:
                c = r["cycle_ms"]
                print(f"  its GA cycle alone: {c['compiled']:.3f} ms a generation "
                      f"(the Python reference {c['python']:.3f})")  # fmt: skip
    return out

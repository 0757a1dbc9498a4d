"""Evaluate genomes for any optimizer: the fitness function an ask/tell loop needs.

An outside optimizer (CMA-ES from ``cma``, an evosax-style strategy, Nevergrad, ...) proposes
genomes; :func:`evaluate_genomes` scores them on a preset's world and brain exactly as
``evobrains run`` would, and :func:`genome_bounds` gives the box they live in::

    import cma, evobrains
    low, high = evobrains.genome_bounds("foraging-lrnn-changing")
    es = cma.CMAEvolutionStrategy((low + high) / 2, 0.3, {"bounds": [low, high]})
    gen = 0
    while not es.stop():
        x = np.array(es.ask())
        f = evobrains.evaluate_genomes("foraging-lrnn-changing", x, seed=0, generation=gen)
        es.tell(x, -f)  # cma minimises; evobrains fitness is maximised
        gen += 1

Only the core install is needed (the example uses the ``interop`` extra's ``cma``).
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np

from ..config import Config, load_config
from ..seeding import episode_seeds
from ..tasks import Problem, ProblemSpec, build_problem

__all__ = ["evaluate_genomes", "genome_bounds", "problem_for"]


@functools.lru_cache(maxsize=32)
def _preset(name: str) -> Config:
    return load_config(name)


def _config(preset_or_config: str | Path | Config) -> Config:
    if isinstance(preset_or_config, Config):
        return preset_or_config
    p = str(preset_or_config)
    if p.endswith(".toml") or Path(p).exists():
        return load_config(p)  # a file may change between calls: read it each time
    return _preset(p)


@functools.lru_cache(maxsize=32)
def _problem(task: str, sections_json: str, seed: int) -> Problem:
    return build_problem(ProblemSpec(task, json.loads(sections_json), seed))


def problem_for(preset_or_config: str | Path | Config, *, seed: int = 0) -> Problem:
    """The :class:`~evobrains.tasks.Problem` a run of this config with run seed ``seed``
    evaluates (built once per config and seed, then cached)."""
    spec = _config(preset_or_config).problem_spec()
    return _problem(spec.task, json.dumps(spec.sections, sort_keys=True), int(seed))


def evaluate_genomes(
    preset_or_config: str | Path | Config,
    genomes: np.ndarray,
    *,
    seed: int,
    episodes: int = 1,
    generation: int = 0,
    ids: np.ndarray | None = None,
    phase: int | np.ndarray = 0,
    out_of_bounds: str = "error",
) -> np.ndarray:
    """Fitness (N,) of genomes (N, G): the mean over ``episodes`` episodes, to be maximised.

    Args:
        preset_or_config: a preset name (``evobrains presets``), a TOML path or a
            :class:`~evobrains.config.Config`; its task, world and brain are used (its
            algorithm settings are not).
        genomes: (N, G) float64 within :func:`genome_bounds`; structural genes (unit counts)
            are decoded with ceil as in a run.
        seed: the run seed. It fixes the world's layout (``seeding.world_seed``) and, with
            ``generation``, ``ids`` and ``phase``, every episode seed
            (``seeding.episode_seeds(seed, generation, ids, episodes, phase=phase)``).
        episodes: episodes per genome (K).
        generation: the generation counter; give each generation its own to draw fresh
            episodes (as a run does), or keep it fixed for a deterministic objective.
        ids: (N,) individual ids for the episode seeds; ``arange(N)`` when None.
        phase: the evaluation phase within a generation (GAOT's batches), or one per
            genome: ``ids, phase = request.seed_rows()`` of an algorithm's
            :class:`~evobrains.evolution.base.EvalRequest` reproduces a run's evaluations.
        out_of_bounds: ``"error"`` (a gene outside :func:`genome_bounds` raises, naming the
            row, the gene and its bounds) or ``"clip"`` (genes are clipped into the box, as
            an optimizer's repair step would).

    Returns:
        (N,) float64: the same values for a row whatever the batch, the threads or the
        machine (docs/architecture.md, invariant 3).
    """
    problem = problem_for(preset_or_config, seed=seed)
    g = np.asarray(genomes, dtype=np.float64)
    if g.ndim == 1:
        g = g[None, :]
    n = g.shape[0]
    g = _in_bounds(g, problem.layout, out_of_bounds)
    rows = np.arange(n) if ids is None else np.asarray(ids, dtype=np.int64).reshape(-1)
    if rows.size != n:
        raise ValueError(f"ids: got {rows.size}; allowed: one per genome ({n})")
    if isinstance(episodes, bool) or not isinstance(episodes, (int, np.integer)) or episodes < 1:
        raise ValueError(f"episodes: got {episodes!r}; allowed: an integer >= 1")
    seeds = episode_seeds(seed, generation, rows, int(episodes), phase=phase)
    return np.asarray(problem.evaluate(g, seeds), dtype=np.float64).mean(axis=1)


def _in_bounds(g: np.ndarray, layout: object, how: str) -> np.ndarray:
    if how not in ("error", "clip"):
        raise ValueError(f"out_of_bounds: got {how!r}; allowed: 'error' or 'clip'")
    if g.ndim != 2 or g.shape[1] != layout.size:
        return g  # the problem names the shape error
    if how == "clip":
        return np.clip(g, layout.low, layout.high)
    bad = (g < layout.low) | (g > layout.high)
    if bad.any():
        r, k = (int(v) for v in np.argwhere(bad)[0])
        raise ValueError(
            f"genomes: row {r} gene {k} is {g[r, k]!r}; allowed: within the layout's bounds "
            f"[{layout.low[k]:g}, {layout.high[k]:g}] (or out_of_bounds='clip')"
        )
    return g


def genome_bounds(preset_or_config: str | Path | Config) -> tuple[np.ndarray, np.ndarray]:
    """(low, high), each (G,) float64: the box of the preset's genome layout."""
    layout = problem_for(preset_or_config).layout
    return layout.low.copy(), layout.high.copy()

"""Run an experiment into a run directory, and resume it exactly.

The loop is the data flow of docs/architecture.md: ``algorithm.ask()`` -> genomes -> episode
seeds from (run seed, generation, phase, row, episode) -> ``evaluator`` -> mean over episodes ->
``algorithm.tell`` -> a metrics row per generation and a checkpoint every
``checkpoint_every`` generations. Everything that decides a result is in the checkpoint
(population, stored fitness, generator state, counters) or derived from the config, so a
resumed run is bit-identical to one never interrupted.

One process writes a run directory at a time: both functions hold its
:class:`~evobrains.runs.lock.DirectoryLock` while they write, and a second writer gets
:class:`~evobrains.runs.lock.DirectoryLocked` at once, before it has changed anything. A write
the disk refuses stops the run with :class:`~evobrains.runs.atomic.WriteFailed` and writes
nothing more: the last checkpoint stays readable, and a resume continues from it.

A run writes numbers, not figures: the run report (:func:`evobrains.report.build_run_report`)
is built by whoever asks for it (``evobrains run`` does, unless ``--no-report`` or
``traces = false``), from the run directory alone.
"""

from __future__ import annotations

import math
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__, seeding
from ..config import ArmConfig, Config, config_from_dict
from ..evaluate import Evaluator, make_evaluator
from ..evaluate.base import descriptor_count
from ..evaluate.ray_backend import ClusterLost
from ..evolution import ALGORITHMS
from ..evolution.archive import check_restarts
from ..evolution.base import AskTell, QualityDiversity
from ..params import ConfigError
from ..tasks import TASKS, Problem, build_problem
from . import stopping
from .atomic import WriteFailed
from .checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from .extend import extended
from .lock import DirectoryLock
from .progress import Progress
from .rundir import RunDir
from .stage import Stage

__all__ = [
    "RunResult",
    "run_experiment",
    "resume_run",
    "load_run_config",
    "run_info",
    "RunStopped",
]


class RunStopped(RuntimeError):
    """Raised after a clean stop (Ctrl-C): the last completed generation is checkpointed."""


@dataclass(frozen=True)
class RunResult:
    run_dir: Path
    best_genome: np.ndarray
    best_fitness: float
    generations: int
    evaluations: int
    wall_s: float


def _check_descriptors(config: Config, problem: Problem) -> None:
    """An algorithm that needs behaviour descriptors needs a problem that gives them."""
    if not issubclass(ALGORITHMS[config.run.algorithm][1], QualityDiversity):
        return
    have, want = descriptor_count(problem), config.algorithm.descriptors
    if have == 0:
        raise ConfigError(
            f"algorithm: got {config.run.algorithm!r}; allowed: a task with behaviour "
            f"descriptors for it (task {config.run.task!r} has none)"
        )
    if have != want:
        raise ConfigError(
            f"{config.run.algorithm}.descriptors: got {want}; allowed: {have} "
            f"(task {config.run.task!r} gives {', '.join(problem.descriptor_names)})"
        )


def _check_selection(config: Config, problem: Problem) -> None:
    """A selection gate names one of the task's descriptors and needs a selection."""
    gate = config.evaluation.select_gate
    if not gate:
        return
    names = tuple(getattr(problem, "descriptor_names", ()))
    if gate not in names:
        allowed = ", ".join(repr(n) for n in names) or "none: the task has no descriptors"
        raise ConfigError(f"evaluation.select_gate: got {gate!r}; allowed: '', {allowed}")
    if config.evaluation.select_top < 1:
        raise ConfigError(
            f"evaluation.select_gate: got {gate!r} with select_top = 0; allowed: a gate only "
            "with a selection (select_top >= 1)"
        )


def _check_restarts(config: Config) -> None:
    """Every search of a run with restarts gets a generation (checked before a directory is
    made; the algorithm checks it again for callers that build it themselves)."""
    restarts = getattr(config.algorithm, "restarts", 1)
    check_restarts(config.run.algorithm, restarts, config.run.generations)


def _check_training_start(config: Config) -> None:
    """Episodes that change during a run need an algorithm that re-scores what it keeps."""
    start = TASKS[config.run.task].training_from(config.sections)
    cls = ALGORITHMS[config.run.algorithm][1]
    if start and not hasattr(cls, "world_changed"):
        archives = ", ".join(k for k, (_, c) in ALGORITHMS.items() if hasattr(c, "world_changed"))
        raise ConfigError(
            f"training.from_generation: got {start}; allowed: 0 with algorithm "
            f"{config.run.algorithm!r} (only an archive search re-scores what it keeps when "
            f"the episodes change: {archives})"
        )


def _make_algorithm(config: Config, problem: Problem) -> AskTell:
    _check_descriptors(config, problem)
    _check_selection(config, problem)
    cls = ALGORITHMS[config.run.algorithm][1]
    rng = seeding.generator(config.run.seed, seeding.ALGORITHM)
    return cls(
        problem.layout,
        config.algorithm,
        population=config.run.population,
        generations=config.run.generations,
        rng=rng,
    )


def load_run_config(run_dir: RunDir) -> Config | ArmConfig:
    """The run's config.toml, validated (an arm run's is an :class:`ArmConfig`)."""
    import tomllib

    try:
        data = tomllib.loads(run_dir.config_path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{run_dir.config_path}: not valid TOML ({e})") from None
    return config_from_dict(data, name=run_dir.path.name)


def run_experiment(
    config: Config,
    out_dir: str | Path,
    *,
    progress: str = "auto",
    stop_after: int | None = None,
) -> RunResult:
    """Run ``config`` into a new directory ``out_dir``.

    ``stop_after`` stops cleanly after that generation (with a checkpoint), as a kill would
    but without losing work: used by tests and by schedulers with time slots.
    """
    _refuse_arm(config)
    spec = config.problem_spec(training=True)  # the search's own episodes
    problem = build_problem(spec)  # fails before anything is written
    _check_restarts(config)
    _check_training_start(config)
    algo = _make_algorithm(config, problem)  # so do its checks (descriptors, selection, own)
    stage = Stage(config, -1, problem)
    try:
        RunDir.check_new(out_dir)
        with DirectoryLock(out_dir, what="run directory"):
            try:
                rd = RunDir.create(out_dir, config.to_toml())
                rd.write_info(_info(config, status="running"))
            except WriteFailed as e:
                e.then = f"nothing was run: free space, remove {out_dir} and run again"
                raise
            return _loop(
                config,
                rd,
                stage,
                algo,
                progress=progress,
                stop_after=stop_after,
                wall_before=0.0,
            )
    except WriteFailed as e:
        raise _resumable(e, Path(out_dir)) from None
    finally:
        stage.close()


def _refuse_arm(config: Config | ArmConfig) -> None:
    if isinstance(config, ArmConfig):
        raise ConfigError(
            "task: got 'arm'; allowed here: a search task (an arm run is run and resumed by "
            "evobrains.runs.run_active and resume_active, as `evobrains run` and `resume` do)"
        )


def _resumable(e: WriteFailed, path: Path) -> WriteFailed:
    if not e.then:
        e.then = (
            "the last checkpoint is kept: free space (or make the folder writable), then "
            f"`evobrains resume {path}`"
        )
    return e


def resume_run(
    out_dir: str | Path,
    *,
    progress: str = "auto",
    stop_after: int | None = None,
    backend: str | None = None,
    overrides: dict[str, Any] | None = None,
    generations: int | None = None,
) -> RunResult:
    """Continue a stopped or killed run from its last checkpoint to the same result.

    ``backend`` (and evaluation ``overrides`` such as ``address``/``workers``) may differ
    from the original run: they change where work runs, never what it computes.
    ``generations``: continue the run, finished or not, to that many generations in all
    (written to its config.toml); the result is the run a config with that total makes,
    which holds only for an algorithm that never reads its total (its
    ``total_dependence``: MAP-Elites and CMA-ME without restarts, GAOT and the steady-state
    EA without non-uniform mutations); for the others it is a ConfigError.
    """
    rd = RunDir(out_dir).require()
    try:
        with DirectoryLock(rd.path, what="run directory"):  # before anything is read or changed
            return _resume(
                rd,
                progress=progress,
                stop_after=stop_after,
                backend=backend,
                overrides=overrides,
                generations=generations,
            )
    except WriteFailed as e:
        raise _resumable(e, rd.path) from None


def _resume(
    rd: RunDir,
    *,
    progress: str,
    stop_after: int | None,
    backend: str | None,
    overrides: dict[str, Any] | None,
    generations: int | None = None,
) -> RunResult:
    config = load_run_config(rd)
    _refuse_arm(config)
    if generations is not None:
        config = extended(rd, config, generations)
    if backend is not None or overrides:
        ev = config.evaluation.replace(
            **{**(overrides or {}), **({"backend": backend} if backend else {})}
        )
        config = Config(config.run, config.algorithm, ev, config.sections, config.name)
    problem = build_problem(config.problem_spec(training=True))
    stage: Stage | None = None
    try:
        cls = ALGORITHMS[config.run.algorithm][1]
        wall_before = 0.0
        if rd.checkpoint_path.is_file():
            arrays, meta = load_checkpoint(rd.checkpoint_path)
            if meta.get("seed") != config.run.seed:
                raise CheckpointError(
                    f"checkpoint {rd.checkpoint_path}: made by seed {meta.get('seed')}, "
                    f"config.toml says {config.run.seed} (a foreign checkpoint?)"
                )
            try:
                algo = cls.from_state(
                    problem.layout,
                    config.algorithm,
                    arrays,
                    meta["algo"],
                    population=config.run.population,
                    generations=config.run.generations,
                )
            except (KeyError, ValueError) as e:
                raise CheckpointError(f"checkpoint {rd.checkpoint_path}: {e}") from None
            wall_before = float(meta.get("wall_s", 0.0))
            rd.truncate_metrics(algo.generation)
        else:  # killed before the first checkpoint: start again
            algo = _make_algorithm(config, problem)
            rd.truncate_metrics(-1)
        if algo.done and rd.best_path.is_file():
            best_genome = np.array(rd.best()["genome"], dtype=np.float64)
            return RunResult(
                rd.path,
                best_genome,
                float(rd.best()["fitness"]),
                algo.generation,
                algo.evaluations,
                wall_before,
            )
        stage = Stage(config, algo.generation if algo.started else -1, problem)
        return _loop(
            config,
            rd,
            stage,
            algo,
            progress=progress,
            stop_after=stop_after,
            wall_before=wall_before,
        )
    finally:
        if stage is not None:
            stage.close()


def _loop(
    config: Config,
    rd: RunDir,
    stage: Stage,
    algo: AskTell,
    *,
    progress: str,
    stop_after: int | None,
    wall_before: float,
) -> RunResult:
    run = config.run
    episodes = config.evaluation.episodes
    t0 = time.perf_counter()
    first = ALGORITHMS[run.algorithm][1].first_generation
    with_descriptors = isinstance(algo, QualityDiversity)
    done_before = (algo.generation - first + 1) if algo.started else 0
    total = run.generations - first + 1
    last_state: tuple | None = None
    # a checkpoint of GAOT's 500 rows costs ~4 ms (most of it the fsync): at 10 ms a
    # generation, every 10th would be 4 % of the run; at most one a checkpoint_min_s
    last_saved = [-math.inf]

    def checkpoint(state: tuple) -> None:
        arrays, meta = state
        rd.sync_metrics()  # the rows the checkpoint counts on are on disk before it is
        save_checkpoint(rd.checkpoint_path, arrays, meta)
        last_saved[0] = time.perf_counter()

    with Progress(total, rd.path.name, mode=progress, initial=done_before) as bar:
        try:
            while not algo.done:
                stage.advance(algo, algo.generation + 1 if algo.started else first)
                evaluator = stage.evaluator
                req = algo.ask()
                seeds = req.episode_seeds(run.seed, episodes)
                if with_descriptors:
                    fit, desc = evaluator(req.genomes, seeds, descriptors=True)
                    stats = algo.tell(np.asarray(fit, dtype=np.float64).mean(axis=1), desc)
                else:
                    fit = evaluator(req.genomes, seeds)
                    fit = np.asarray(fit, dtype=np.float64).reshape(len(req.ids), episodes)
                    stats = algo.tell(fit.mean(axis=1))
                if stats is None:
                    continue
                wall = wall_before + time.perf_counter() - t0
                rd.append_metrics(
                    {
                        "generation": stats.generation,
                        "evaluations": stats.evaluations,
                        "best": stats.best,
                        "mean": stats.mean,
                        "std": stats.std,
                        "wall_s": wall,
                    }
                )
                arrays, meta = algo.state()
                last_state = (arrays, {"algo": meta, "seed": run.seed, "wall_s": wall})
                bar.update(1, best=stats.best, mean=stats.mean)
                due = stats.generation % run.checkpoint_every == 0 and (
                    time.perf_counter() - last_saved[0] >= run.checkpoint_min_s
                )
                if due or algo.done:
                    checkpoint(last_state)
                if stop_after is not None and stats.generation >= stop_after and not algo.done:
                    raise RunStopped(f"stopped after generation {stats.generation}")
                if stopping.asked() and not algo.done:
                    raise KeyboardInterrupt  # a pool process's Ctrl-C, between generations
        except (KeyboardInterrupt, RunStopped, ClusterLost) as e:
            if last_state is not None:
                checkpoint(last_state)
            rd.write_info(_info(config, status="stopped"))
            if isinstance(e, KeyboardInterrupt):
                raise RunStopped(
                    f"interrupted; the last completed generation is checkpointed. "
                    f"Continue with: evobrains resume {rd.path}"
                ) from None
            if isinstance(e, ClusterLost):
                raise ClusterLost(
                    f"{e}; the last completed generation is checkpointed. "
                    f"Continue with: evobrains resume {rd.path} [--backend local]"
                ) from None
            raise
    genome, fitness = algo.best()
    extra: dict[str, Any] = {}
    problem = stage.problem
    chosen = _select(config, stage.evaluator, algo, problem)
    if chosen is not None:  # the reported genome and its fitness are the selection's
        genome, fitness, extra = chosen
        extra["archive_best_fitness"] = algo.best()[1]
    wall = wall_before + time.perf_counter() - t0
    rd.write_best(
        {
            **extra,
            "fitness": fitness,
            "generation": algo.generation,
            "evaluations": algo.evaluations,
            "genome": genome.tolist(),
            "layout": problem.layout.describe(),
            "decoded": problem.describe(genome),
        }
    )
    rd.write_info({**_info(config, status="finished"), "wall_s": wall})
    return RunResult(rd.path, genome, fitness, algo.generation, algo.evaluations, wall)


def _select(config: Config, evaluator: Evaluator, algo: AskTell, problem: Problem) -> tuple | None:
    """With ``evaluation.select_top = k`` and a quality-diversity algorithm: re-score
    its k best on ``select_episodes`` held-out selection episodes (the same for each, never
    the test episodes) and keep the best mean. A lucky score on a few episodes is how
    archives mislead; choosing the reported genome is part of the search. With
    ``select_gate``, the candidates whose descriptor reaches ``select_gate_min`` on those
    episodes come first: a deceptive task's fittest candidate can be one that does not do
    the task's step the gate measures (Capi & Doya: one that does not alternate at the nest)."""
    ev = config.evaluation
    if ev.select_top < 1 or not isinstance(algo, QualityDiversity):
        return None
    if ev.select_world == "test":  # the run's test world, on its selection episodes
        spec = config.problem_spec()
        test = build_problem(spec)
        on_test = make_evaluator(spec, ev, test)
        try:
            return _select_in(config, on_test, algo, test)
        finally:
            on_test.close()
    return _select_in(config, evaluator, algo, problem)


def _select_in(
    config: Config, evaluator: Evaluator, algo: QualityDiversity, problem: Problem
) -> tuple:
    ev = config.evaluation
    cands = algo.candidates(ev.select_top)
    selection = seeding.selection_seeds(config.run.seed, ev.select_episodes)
    seeds = np.repeat(selection[None], cands.shape[0], axis=0)
    info: dict[str, Any] = {"candidates": int(cands.shape[0]), "episodes": ev.select_episodes}
    if ev.select_world != "search":
        info["world"] = ev.select_world
    if ev.select_gate:
        fit, desc = evaluator(cands, seeds, descriptors=True)
        scores = np.asarray(fit, dtype=np.float64).mean(axis=1)
        names = tuple(problem.descriptor_names)
        value = np.asarray(desc, dtype=np.float64)[:, names.index(ev.select_gate)]
        passed = value >= ev.select_gate_min
        k = int(np.argmax(np.where(passed, scores, -np.inf) if passed.any() else scores))
        info["gate"] = {
            "descriptor": ev.select_gate,
            "minimum": ev.select_gate_min,
            "passed": int(passed.sum()),
            "values": [float(v) for v in value],
        }
    else:
        scores = np.asarray(evaluator(cands, seeds), dtype=np.float64).mean(axis=1)
        k = int(np.argmax(scores))
    info.update(rank=k, scores=[float(v) for v in scores])
    return cands[k], float(scores[k]), {"selection": info}


def _info(config: Config, *, status: str) -> dict[str, Any]:
    return run_info(
        status, seed=config.run.seed, task=config.run.task, algorithm=config.run.algorithm
    )


def run_info(status: str, **fields: Any) -> dict[str, Any]:
    """What run.json says of any run: its status, the versions and machine, ``fields`` (seed,
    task, ...) and the time."""
    import numba

    return {
        "status": status,
        "evobrains": __version__,
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "numba": numba.__version__,
        "platform": platform.platform(),
        "machine": platform.machine(),
        **fields,
        "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }

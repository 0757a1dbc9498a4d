"""Whole runs as jobs: one after another here, or side by side as Ray tasks.

``run_jobs([(config, run_dir), ...], backend=..., progress=...)`` is what the ``reproduce``
drivers call for their arms and seeds. Each job is an ordinary run
(:func:`evobrains.runs.run_experiment`) with the local backend, so a job's run directory holds
the same numbers whichever backend ran it:

- ``backend="local"``: the jobs run side by side in ``workers`` processes of this machine
  (0 or 1: one after another in this process; the CLI passes one per core), each with one
  numba thread (spawned processes: a script that calls this with ``workers`` >= 2 needs the
  ``if __name__ == "__main__":`` guard, as every ``multiprocessing`` program does): a run of
  the paper's GA evaluates a few dozen rows a generation, too few to keep two threads busy,
  so whole runs in parallel are what use the cores (one job: in this process, all threads).
  A run's numbers do not depend on the process or the thread count: the files are the same;
- ``backend="ray"``: every job is one Ray task (one CPU). The task runs into a scratch folder
  on its worker and sends the run directory's files back, and this process writes them into
  ``run_dir``; so the cluster needs no shared file system. A task whose worker or node is lost
  is run again from its start by Ray (``evaluation.max_retries``): the result is the same,
  since a run depends only on its config. A cluster that disappears raises
  :class:`~evobrains.evaluate.ray_backend.ClusterLost` after writing every finished run.

A job whose directory already holds a finished run of the same config is not run again, and a
stopped or killed one is resumed from its checkpoint, so a reproduction that was killed or lost
its cluster continues where it was (``evobrains resume DIR``); progress says how many runs were
already finished. Each run directory is written under its lock (:mod:`evobrains.runs.lock`),
the Ray results too, when this process writes them back.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from ..config import Config, config_from_dict
from ..params import ConfigError
from . import stopping
from .atomic import atomic_write_bytes
from .lock import LOCK_NAME, DirectoryLock, exit_with_parent
from .progress import Progress
from .rundir import RunDir
from .runner import RunResult, RunStopped, load_run_config, resume_run, run_experiment

__all__ = ["run_jobs"]

_LIVENESS_S = 10.0  # how often a waiting driver checks that the cluster is still there


def _local_config(config: Config) -> Config:
    """The job's config with the local backend: where a job runs is run_jobs' choice."""
    if config.evaluation.backend == "local":
        return config
    ev = config.evaluation.replace(backend="local", address="", workers=0)
    return Config(config.run, config.algorithm, ev, config.sections, config.name)


def _without_evaluation(data: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in data.items() if k != "evaluation"}


def _existing(config: Config, path: Path) -> str:
    """'new', 'finished' or 'partial' for a job's directory; another config's run is an error."""
    if RunDir.is_new(path):
        return "new"
    rd = RunDir(path)
    if not rd.is_run():
        raise ConfigError(f"run directory: got {str(path)!r}; allowed: a new or empty directory")
    if _without_evaluation(load_run_config(rd).to_dict()) != _without_evaluation(config.to_dict()):
        raise ConfigError(
            f"run directory: got {str(path)!r}, which holds a run of another config; "
            "allowed: a new or empty directory, or a run of the same config"
        )
    return "finished" if rd.is_finished() else "partial"


def _finished(path: Path) -> RunResult:
    """The result of a finished run, read back from its files (nothing is written)."""
    rd = RunDir(path)
    b = rd.best()
    info = json.loads(rd.info_path.read_text(encoding="utf-8"))
    genome = np.array(b["genome"], dtype=np.float64)
    wall = float(info.get("wall_s", 0.0))
    return RunResult(path, genome, float(b["fitness"]), b["generation"], b["evaluations"], wall)


def _run_here(config: Config, path: Path, *, progress: str) -> RunResult:
    state = _existing(config, path)
    if state == "new":
        return run_experiment(config, path, progress=progress)
    if state == "finished":
        return _finished(path)
    return resume_run(path, progress=progress, backend="local")


def _read_files(root: Path) -> dict[str, bytes]:
    """A run directory's files, but its lock and stray temp files (they stay where they are)."""
    return {
        p.relative_to(root).as_posix(): p.read_bytes()
        for p in sorted(root.rglob("*"))
        if p.is_file() and p.name != LOCK_NAME and not p.name.startswith(".tmp-")
    }


def _local_worker_start(parent: int) -> None:
    import signal

    import numba

    numba.set_num_threads(1)  # the pool's processes share the cores between them
    signal.signal(signal.SIGINT, _on_sigint)
    # a killed reproduction must not leave workers finishing (and writing) its runs, or
    # idling, behind it; the pid comes from the parent, which may have died before we got here
    exit_with_parent(parent)


def _on_sigint(signum: int, frame: object) -> None:
    """A pool process's SIGINT: the run in progress stops after its generation, as at a
    Ctrl-C (:mod:`.stopping`), and the process starts no other (the pool has one job queued
    ahead, which would otherwise run to its end while the command waits). Later SIGINTs,
    which the command forwards and a terminal's second Ctrl-C sends, change nothing, and an
    idle process prints no traceback."""
    stopping.ask()


def _local_job(config_toml: str, name: str, path: str) -> str:
    """One job in a pool process: the run writes its own directory, as in this process."""
    if stopping.asked():  # a SIGINT after this check stops the run at its first generation
        raise RunStopped(f"{Path(path).name}: not started, the command was stopped")
    config = config_from_dict(tomllib.loads(config_toml), name=name)
    _run_here(config, Path(path), progress="quiet")
    return path


def _run_in_processes(
    jobs: list[tuple[Config, Path]], states: list[str], *, bar: Progress, workers: int
) -> list[RunResult]:
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    todo = [i for i, st in enumerate(states) if st != "finished"]
    # spawn, not fork: a forked child of a process whose numba threads have started can hang;
    # and a spawned child (fork, then exec) keeps no descriptor but its pipes, so none of this
    # process's locks (the reproduction's .lock): a worker that outlived a kill for an instant
    # would not keep `evobrains resume` out (forked children close theirs: runs/lock.py)
    ctx = multiprocessing.get_context("spawn")
    start = {"initializer": _local_worker_start, "initargs": (os.getpid(),)}
    with ProcessPoolExecutor(min(workers, len(todo)), mp_context=ctx, **start) as pool:
        pending = {
            pool.submit(_local_job, jobs[i][0].to_toml(), jobs[i][0].name, str(jobs[i][1])): i
            for i in todo
        }
        try:
            while pending:
                done, _ = wait(list(pending), return_when=FIRST_COMPLETED)
                for fut in done:
                    i = pending.pop(fut)
                    fut.result()  # a failed run raises here, with its own message
                    bar.update(1, done=jobs[i][1].name)
        except BaseException:
            for fut in pending:
                fut.cancel()
            _forward_stop(multiprocessing.active_children())
            raise
    return [_finished(p) for _, p in jobs]


def _forward_stop(workers: list[Any]) -> None:
    """Stop the pool's runs after their generation in progress when this process stops (a
    Ctrl-C that reached only this process, a failed run): SIGINT, which :func:`_on_sigint`
    turns into a stop asked; a worker that had one already changes nothing."""
    import signal

    for w in workers:
        try:
            os.kill(w.pid, signal.SIGINT)
        except (OSError, TypeError):  # gone already (or never started: no pid)
            pass


def _job_task(
    config_toml: str, name: str, run_name: str, files: dict[str, bytes]
) -> dict[str, Any]:
    """The body of one Ray task: a whole run in a scratch folder, returned as files."""
    import numba

    # one CPU per task (Ray's num_cpus=1): numba's threads must not take the node's others
    numba.set_num_threads(1)
    config = config_from_dict(tomllib.loads(config_toml), name=name)
    scratch = Path(tempfile.mkdtemp(prefix="evobrains-job-"))
    try:
        # the folder keeps the job's own name: reports and progress use it
        path = scratch / run_name
        for rel, data in files.items():
            atomic_write_bytes(path / rel, data)
        result = _run_here(config, path, progress="quiet")
        return {
            "files": _read_files(path),
            "best_genome": np.asarray(result.best_genome, dtype=np.float64),
            "best_fitness": result.best_fitness,
            "generations": result.generations,
            "evaluations": result.evaluations,
            "wall_s": result.wall_s,
        }
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _write_back(path: Path, out: dict[str, Any]) -> RunResult:
    # checkpoint and metrics first, best.json and run.json (the "finished" marks) last, so an
    # interrupted write-back reads as a partial run and is resumed, never as a finished one
    names = sorted(out["files"], key=lambda n: n in ("best.json", "run.json"))
    with DirectoryLock(path, what="run directory"):
        for rel in names:
            atomic_write_bytes(path / rel, out["files"][rel])
    return RunResult(
        path,
        out["best_genome"],
        float(out["best_fitness"]),
        int(out["generations"]),
        int(out["evaluations"]),
        float(out["wall_s"]),
    )


def _run_on_ray(
    jobs: list[tuple[Config, Path]],
    *,
    bar: Progress,
    address: str,
    workers: int,
) -> list[RunResult]:
    from ..evaluate.ray_backend import ClusterLost, cluster_alive, connect, import_ray

    ray = import_ray()
    owns = connect(address, workers)
    try:
        results: list[RunResult | None] = [None] * len(jobs)
        task = ray.remote(num_cpus=1)(_job_task)
        refs: dict[Any, int] = {}
        for i, (config, path) in enumerate(jobs):
            state = _existing(config, path)
            if state == "finished":  # counted in the bar's start
                results[i] = _run_here(config, path, progress="quiet")
                continue
            files = _read_files(path) if state == "partial" else {}
            ref = task.options(max_retries=config.evaluation.max_retries).remote(
                config.to_toml(), config.name, path.name, files
            )
            refs[ref] = i
        last_check = time.monotonic()
        while refs:
            done, _ = ray.wait(list(refs), num_returns=1, timeout=1.0)
            for ref in done:
                i = refs.pop(ref)
                try:
                    out = ray.get(ref)
                except ray.exceptions.RayTaskError as e:  # the run itself failed
                    raise e.as_instanceof_cause() from None
                except ray.exceptions.RayError as e:  # lost more often than max_retries
                    raise ClusterLost(
                        f"ray: run {jobs[i][1]} was lost ({type(e).__name__}); "
                        f"{sum(r is not None for r in results)} of {len(jobs)} runs are written"
                    ) from None
                results[i] = _write_back(jobs[i][1], out)
                bar.update(1, done=jobs[i][1].name)
            if not done and time.monotonic() - last_check > _LIVENESS_S:
                last_check = time.monotonic()
                if not cluster_alive(ray):
                    raise ClusterLost(
                        f"ray: the cluster is gone; {sum(r is not None for r in results)} of "
                        f"{len(jobs)} runs are written (run the same jobs again to continue)"
                    )
        return [r for r in results if r is not None]
    finally:
        if owns:
            try:
                ray.shutdown()
            except Exception:  # noqa: BLE001 - a dead cluster: nothing left to stop
                pass


def run_jobs(
    jobs: list[tuple[Config, Path]],
    *,
    backend: str = "local",
    progress: bool = True,
    address: str = "",
    workers: int = 0,
) -> list[RunResult]:
    """Run whole runs; one RunResult per job, in the order given.

    ``backend``: 'local' (``workers`` processes here; 0 or 1: one after another in this
    process) or 'ray' (concurrent Ray tasks, one CPU each). ``address``: a Ray cluster
    ('auto' or HOST:PORT); with none ('') a local Ray instance with ``workers`` CPUs (0 = all)
    is started and stopped. Each job's run directory
    holds numbers only; build reports with :func:`evobrains.report.build_run_report`.
    ``progress`` shows which runs are done and an ETA over the runs.
    """
    if backend not in ("local", "ray"):
        raise ConfigError(f"backend: got {backend!r}; allowed: local, ray")
    jobs = [(_local_config(c), Path(p)) for c, p in jobs]
    paths = [p.resolve() for _, p in jobs]
    if len(set(paths)) != len(paths):
        dup = next(str(p) for p in paths if paths.count(p) > 1)
        raise ConfigError(f"run directory: got {dup!r} for two jobs; allowed: one per job")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
        raise ConfigError(f"workers: got {workers!r}; allowed: an integer >= 0")
    mode = ("lines" if not sys.stderr.isatty() else "bar") if progress else "quiet"
    states = [_existing(c, p) for c, p in jobs]  # also: a foreign run fails before any work
    finished = states.count("finished")
    with Progress(len(jobs), "runs", mode=mode, every_s=0.0, initial=finished) as bar:
        if finished or "partial" in states:
            bar.write(
                f"runs: {finished} of {len(jobs)} already finished (kept), "
                f"{states.count('partial')} to resume from their checkpoints, "
                f"{states.count('new')} to start"
            )
        if backend == "ray":
            return _run_on_ray(jobs, bar=bar, address=address or "", workers=workers)
        n_proc = workers or 1
        if n_proc > 1 and len(jobs) - finished > 1:
            return _run_in_processes(jobs, states, bar=bar, workers=n_proc)
        results = []
        for (config, path), state in zip(jobs, states):
            # one run at a time: its own progress bar when there is a terminal to show it
            inner = "bar" if mode == "bar" else "quiet"
            results.append(_run_here(config, path, progress=inner))
            if state != "finished":
                bar.update(1, done=path.name)
        return results

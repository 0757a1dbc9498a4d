"""Run an arm config (``task = "arm"``) into a run directory, and resume it exactly.

The counterpart of :mod:`.runner` for active learning: the loop is
:class:`evobrains.active.ActiveLoop`, one round at a time. Each round appends a row to
metrics.csv (:data:`~evobrains.runs.rundir.ACTIVE_METRICS_HEADER`), and every
``checkpoint_every`` rounds (and after the last) the loop's whole state goes to the
checkpoint: the network's weights and momentum, the training set, the queue of given
examples, the generator's state, the teacher's log and the rows so far. A resumed run is
therefore bit-identical to one never interrupted (wall times aside).

```
DIR/config.toml            task = "arm", method, seed, [arm], [active], [mlp] (fully resolved)
DIR/metrics.csv            one row per round (examples, queries, epochs, errors, wall_s)
DIR/checkpoint/state.npz   the loop's state after the last checkpointed round
DIR/examples.csv           one row per training example, in order of arrival (at the end)
DIR/result.json            summary, rounds, examples, teacher's query order (at the end)
DIR/run.json               status, versions, seed, method, wall time (written last)
```

One writer at a time (the directory's lock), as for a search; a write the disk refuses stops
the run with :class:`~evobrains.runs.atomic.WriteFailed` and keeps the last checkpoint.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from pathlib import Path
from typing import Any

from threadpoolctl import threadpool_limits

from ..active import ActiveLoop, ActiveResult
from ..config import ArmConfig, Config
from ..params import ConfigError
from ..worlds.arm import Arm
from . import stopping
from .atomic import WriteFailed, atomic_write_json, atomic_write_text
from .checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from .lock import DirectoryLock
from .progress import Progress
from .rundir import ACTIVE_METRICS_HEADER, RunDir
from .runner import RunStopped, _resumable, load_run_config, run_info

__all__ = [
    "run_active",
    "resume_active",
    "run_or_resume_active",
    "active_run_state",
    "load_active_result",
    "rows_csv",
]

RESULT = "result.json"
EXAMPLES = "examples.csv"


def _check(config: Config | ArmConfig) -> ArmConfig:
    if not isinstance(config, ArmConfig):
        raise ConfigError(
            f"task: got {config.run.task!r}; allowed here: 'arm' (a search runs with "
            "evobrains.runs.run_experiment)"
        )
    return config


def _new_loop(config: ArmConfig) -> ActiveLoop:
    return ActiveLoop(
        config.run.method,
        config.run.seed,
        arm=Arm(config.arm),
        params=config.active,
        mlp=config.mlp,
    )


def _info(config: ArmConfig, *, status: str) -> dict[str, Any]:
    return run_info(status, seed=config.run.seed, task=config.run.task, method=config.run.method)


def run_active(
    config: ArmConfig,
    out_dir: str | Path,
    *,
    progress: str = "auto",
    stop_after: int | None = None,
) -> ActiveResult:
    """Run the arm config into a new directory ``out_dir``.

    ``stop_after`` stops cleanly after that round (with a checkpoint), as a kill would but
    without losing work (tests, schedulers with time slots).
    """
    config = _check(config)
    with threadpool_limits(1):
        loop = _new_loop(config)  # fails before anything is written
    try:
        RunDir.check_new(out_dir)
        with DirectoryLock(out_dir, what="run directory"):
            try:
                rd = RunDir.create(out_dir, config.to_toml(), ACTIVE_METRICS_HEADER)
                rd.write_info(_info(config, status="running"))
            except WriteFailed as e:
                e.then = f"nothing was run: free space, remove {out_dir} and run again"
                raise
            return _loop(config, rd, loop, progress=progress, stop_after=stop_after, wall=0.0)
    except WriteFailed as e:
        raise _resumable(e, Path(out_dir)) from None


def resume_active(
    out_dir: str | Path, *, progress: str = "auto", stop_after: int | None = None
) -> ActiveResult:
    """Continue a stopped or killed arm run from its last checkpoint to the same result (a
    finished run's result is read back, nothing is written)."""
    rd = RunDir(out_dir, ACTIVE_METRICS_HEADER).require()
    try:
        with DirectoryLock(rd.path, what="run directory"):  # before anything is read or changed
            config = _check(load_run_config(rd))
            if rd.is_finished(RESULT):
                return load_active_result(rd.path)
            with threadpool_limits(1):
                loop, wall = _restore(rd, config)
            rd.truncate_metrics(len(loop.rounds) - 1)
            return _loop(config, rd, loop, progress=progress, stop_after=stop_after, wall=wall)
    except WriteFailed as e:
        raise _resumable(e, rd.path) from None


def _restore(rd: RunDir, config: ArmConfig) -> tuple[ActiveLoop, float]:
    """The checkpointed loop and the wall time it had taken (killed before the first
    checkpoint: a new loop, from the start)."""
    if not rd.checkpoint_path.is_file():
        return _new_loop(config), 0.0
    arrays, meta = load_checkpoint(rd.checkpoint_path)
    where = f"checkpoint {rd.checkpoint_path}"
    if meta.get("seed") != config.run.seed:
        raise CheckpointError(
            f"{where}: made by seed {meta.get('seed')}, config.toml says {config.run.seed} "
            "(a foreign checkpoint?)"
        )
    try:
        if meta["loop"]["method"] != config.run.method:
            raise ValueError(
                f"made by method {meta['loop']['method']!r}, config.toml says "
                f"{config.run.method!r} (a foreign checkpoint?)"
            )
        loop = ActiveLoop.from_state(
            arrays, meta["loop"], arm=Arm(config.arm), params=config.active, mlp=config.mlp
        )
    except (KeyError, ValueError, TypeError) as e:
        raise CheckpointError(f"{where}: {e}") from None
    return loop, float(meta.get("wall_s", 0.0))


def _loop(
    config: ArmConfig,
    rd: RunDir,
    loop: ActiveLoop,
    *,
    progress: str,
    stop_after: int | None,
    wall: float,
) -> ActiveResult:
    t0, wall_before = time.perf_counter(), wall
    p = config.active
    total = 1 + math.ceil((p.budget - 1) / p.batch)  # rounds, unless the search runs dry
    last_state: tuple | None = None

    def checkpoint(state: tuple) -> None:
        rd.sync_metrics()  # the rows the checkpoint counts on are on disk before it is
        save_checkpoint(rd.checkpoint_path, *state)

    with (
        threadpool_limits(1),  # small matrices: see active.run_method
        Progress(total, rd.path.name, mode=progress, initial=len(loop.rounds)) as bar,
    ):
        try:
            while not loop.done:
                row = loop.step()
                if row is None:
                    break
                wall = wall_before + time.perf_counter() - t0
                rd.append_metrics({**row, "wall_s": wall})
                arrays, meta = loop.state()
                last_state = (arrays, {"loop": meta, "seed": config.run.seed, "wall_s": wall})
                bar.update(1, hand_mm=row["hand_error_mm"])
                if row["round"] % config.run.checkpoint_every == 0 or loop.done:
                    checkpoint(last_state)
                if stop_after is not None and row["round"] >= stop_after and not loop.done:
                    raise RunStopped(f"stopped after round {row['round']}")
                if stopping.asked() and not loop.done:
                    raise KeyboardInterrupt  # a pool process's Ctrl-C, between rounds
        except (KeyboardInterrupt, RunStopped) as e:
            if last_state is not None:
                checkpoint(last_state)
            rd.write_info(_info(config, status="stopped"))
            if isinstance(e, KeyboardInterrupt):
                raise RunStopped(
                    "interrupted; the last completed round is checkpointed. "
                    f"Continue with: evobrains resume {rd.path}"
                ) from None
            raise
    wall = wall_before + time.perf_counter() - t0
    result = loop.result(wall_s=wall)
    atomic_write_text(rd.path / EXAMPLES, rows_csv(result.examples))
    atomic_write_json(
        rd.path / RESULT,
        {
            "summary": result.summary(),
            "rounds": result.rounds,
            "examples": result.examples,
            "query_order": result.query_order,
        },
    )
    rd.write_info({**_info(config, status="finished"), "wall_s": wall})  # last: it is done
    return result


def load_active_result(run_dir: str | Path, *, file: str = RESULT) -> ActiveResult:
    """The result of a finished arm run, read back from its ``result.json`` (``file``: another
    file of the same shape, such as the run.json of a zhang-arm reproduction made before its
    runs were run directories)."""
    path = Path(run_dir) / file
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise ConfigError(f"{path}: not the result of a finished arm run ({e})") from None
    s = d["summary"]
    return ActiveResult(
        method=s["method"],
        seed=int(s["seed"]),
        rounds=d["rounds"],
        examples=d["examples"],
        queries=int(s["queries"]),
        teacher_calls=int(s["teacher_calls"]),
        wall_s=float(s["wall_s"]),
        query_order=d["query_order"],
    )


def active_run_state(config: ArmConfig, path: str | Path) -> str:
    """'new', 'finished' or 'partial' for an arm run's directory; a run of another config
    there is a ConfigError (its files are never mixed with this one's)."""
    if RunDir.is_new(path):
        return "new"
    rd = RunDir(path, ACTIVE_METRICS_HEADER)
    if not rd.is_run():
        raise ConfigError(f"run directory: got {str(path)!r}; allowed: a new or empty directory")
    if load_run_config(rd).to_dict() != config.to_dict():
        raise ConfigError(
            f"run directory: got {str(path)!r}, which holds a run of another config; "
            "allowed: a new or empty directory, or a run of the same config"
        )
    return "finished" if rd.is_finished(RESULT) else "partial"


def run_or_resume_active(
    config: ArmConfig, path: str | Path, *, progress: str = "quiet"
) -> ActiveResult:
    """The run of ``config`` in ``path``: run, resumed from its checkpoint, or read back."""
    state = active_run_state(config, path)
    if state == "new":
        return run_active(config, path, progress=progress)
    if state == "finished":
        return load_active_result(path)
    return resume_active(path, progress=progress)


def rows_csv(rows: list[dict[str, Any]]) -> str:
    """Rows with the same keys as CSV text (header: the first row's keys)."""
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    return buf.getvalue()

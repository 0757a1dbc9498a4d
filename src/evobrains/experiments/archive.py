"""Archive finished runs: their numbers without their checkpoints.

A finished run is its ``config.toml``, ``run.json``, ``best.json`` and ``metrics.csv`` (and
an arm run's ``result.json`` and ``examples.csv``): a few hundred KB, against the megabytes
of its checkpoint, which a finished run no longer needs (a quality-diversity run keeps its
archive's map, ``elites.npz``, read from the checkpoint by
:func:`..report.elite_map.save_elites`, and added to an archived run that lacks it when
the run is archived again). ``evobrains archive SRC DEST`` copies those files of every
finished run under SRC (one run directory, or a reproduction with all of its runs) to the
same place under DEST, and merges them with what DEST holds, so that the runs of one
reproduction made in several places (machines, days, shards of arms) come together in
one folder that is small enough to keep or send:

- ``evobrains report DEST`` rebuilds its claims, figures and report from the runs there;
- a copy of DEST is a reproduction to continue: ``evobrains resume`` keeps the finished runs
  and starts the missing ones.

A run that is not finished is left out and named: without its checkpoint it could only
start again. With ``--unfinished`` it is archived whole, with its last checkpoint, so that a
copy resumes it where it was (a run still going may be archived: its checkpoint is copied
before its metrics, which then cover it); the next archive of it, finished or further on,
replaces it. A finished run that DEST already holds is kept when it is the same result (its
``config.toml`` and ``best.json`` byte-equal) and is an error otherwise: two results of one
config mean two versions of the code, and which to keep is the user's choice. Two
reproductions merge when they are the same one but for their arms (the same paper, seeds,
seed base, quick and variant); DEST's arguments then name the arms of both. Derived files
(claims, figures, the report, and a portfolio's ``runs/`` copies of its chosen member runs)
are not copied: they are rebuilt from the merged runs, but for :data:`CACHES`, which cost
minutes to rebuild and which the report reuses only where their settings still match: their
rows are pooled, SRC's first, and a row of DEST is dropped only where SRC has the same row
(two places may have measured one arm and seed with different settings, and which of the two
a later report wants is not known here: it reuses the one measured with its own settings and
writes back only those).

Each run's files are written into a temporary folder beside their place and renamed into
it, so a crash leaves a run archived whole or not at all; DEST's lock is held meanwhile (one
writer at a time).
"""

from __future__ import annotations

import json
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..params import ConfigError
from ..report.elite_map import ELITES, save_elites
from ..runs import RunDir
from ..runs.atomic import atomic_write_bytes, atomic_write_json, write_errors
from ..runs.checkpoint import CheckpointError, load_checkpoint
from ..runs.lock import DirectoryLock, vacant
from .reproduce import ARGUMENTS, WHAT, read_arguments

__all__ = ["ARCHIVED_FILES", "Archived", "archive", "finished_runs", "read_rows", "merged_rows"]

# what a finished run is, for a reader and for `evobrains resume` (which keeps it)
ARCHIVED_FILES = (
    "config.toml",
    "run.json",
    "best.json",
    "metrics.csv",
    "result.json",
    "examples.csv",
    ELITES,  # an archived quality-diversity run's map, carried when an archive is archived
)
CHECKPOINT = "checkpoint/state.npz"  # an unfinished run's, archived with ``unfinished``
# a reproduction's own file that names its runs' arms besides ARGUMENTS
_DRIVER_RECORD = "reproduce.json"


@dataclass
class Archived:
    """What one :func:`archive` call did, by run path relative to SRC."""

    copied: list[str] = field(default_factory=list)
    kept: list[str] = field(default_factory=list)  # DEST held the same result, or one ahead
    left_out: list[str] = field(default_factory=list)  # not finished
    carried: list[str] = field(default_factory=list)  # not finished, with their checkpoint

    def summary(self, dest: Path) -> str:
        text = (
            f"archived {len(self.copied) + len(self.kept)} finished runs in {dest} "
            f"({len(self.copied)} new, {len(self.kept)} already there)"
        )
        if self.carried:
            text += (f"; {len(self.carried)} unfinished, with their checkpoints: "
                     f"{', '.join(self.carried)}")  # fmt: skip
        if self.left_out:
            text += f"; left out {len(self.left_out)} unfinished: {', '.join(self.left_out)}"
        return text


def is_finished_run(rd: RunDir) -> bool:
    """run.json says finished, and the result it announces is there (a search's best.json,
    an arm run's result.json): both are written before run.json."""
    return rd.is_finished() or rd.is_finished("result.json")


def report_copy(path: Path) -> bool:
    """A portfolio's copy of its chosen member run (``runs/`` of a portfolio variant, its
    best.json naming the choice): the report makes it again from ``searches/``."""
    try:
        best = json.loads((Path(path) / "best.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(best, dict) and "portfolio" in best


def finished_runs(root: Path) -> tuple[list[Path], list[Path]]:
    """The run directories under ``root`` (``root`` itself, for a run): finished, unfinished."""
    dirs = sorted(
        p.parent
        for p in root.rglob("config.toml")
        if not any(
            part.startswith(".tmp") or part.endswith(".tmp")  # half-written copies
            for part in p.relative_to(root).parts
        )
    )
    done = [d for d in dirs if is_finished_run(RunDir(d))]
    return done, [d for d in dirs if d not in done]


def archive(src: str | Path, dest: str | Path, *, unfinished: bool = False) -> Archived:
    """Copy the numbers of every finished run under ``src`` to ``dest`` (see the module);
    ``unfinished``: the unfinished runs too, whole, with their last checkpoint."""
    src, dest = Path(src), Path(dest)
    is_run = (src / "config.toml").is_file()
    args = None if is_run else read_arguments(src)
    if not is_run and args is None:
        raise ConfigError(
            f"SRC: got {str(src)!r}; allowed: a run directory (with config.toml) or a "
            f"reproduction (with {ARGUMENTS})"
        )
    if src.resolve() == dest.resolve():
        raise ConfigError(f"DEST: got {str(dest)!r}, which is SRC; allowed: another folder")
    plan = _plan_top(src, dest, args) if args is not None else {}
    done, partial = finished_runs(src)
    done = [p for p in done if not report_copy(p)]
    carry = [p for p in partial if (p / CHECKPOINT).is_file()] if unfinished else []
    out = Archived(left_out=[_name(p, src) for p in partial if p not in carry])
    moves = []  # every conflict is found before anything is written
    for run in [*done, *carry]:
        there = dest / run.relative_to(src)
        moves.append((run, there, _decide(run, there, run in carry, _name(run, src))))
    caches = {} if is_run else _merged_caches(src, dest)
    with DirectoryLock(dest, what="archive"), write_errors(dest):
        for name, data in plan.items():
            atomic_write_json(dest / name, data)
        for run, there, copy in moves:
            if copy:
                _copy_run(run, there, with_checkpoint=run in carry)
            elif run not in carry and not (there / ELITES).is_file():
                save_elites(run, there)  # archived before maps were kept
            lands = out.kept if not copy else out.carried if run in carry else out.copied
            lands.append(_name(run, src))
        for name, rows in caches.items():
            atomic_write_json(dest / name, rows)
    return out


#: derived files of a reproduction that take minutes to rebuild (capi_doya_2005's tuned
#: certificates and layout ceilings), lists of rows with an arm and a seed
CACHES = ("tuned.json", "ceilings.json")


def read_rows(path: Path, what: str) -> list[dict[str, Any]]:
    """The rows of a cache file ([] when there is none); one that is not a list of rows with
    an arm and a seed is a ``ConfigError`` naming ``what`` (the CLI: one line, exit 2)."""
    if not path.is_file():
        return []
    try:
        rows = json.loads(path.read_text(encoding="utf-8"))
        if not isinstance(rows, list) or not all(
            isinstance(r, dict) and "arm" in r and "seed" in r for r in rows
        ):
            raise ValueError("a row without an arm and a seed")
    except (OSError, ValueError) as e:
        raise ConfigError(
            f"{what}: {str(path)!r} is not a list of rows with an arm and a seed ({e}); "
            "allowed: the file as a report wrote it, or none (delete it to rebuild)"
        ) from None
    return rows


def _merged_caches(src: Path, dest: Path) -> dict[str, list[dict[str, Any]]]:
    """{name: SRC's rows, then DEST's that SRC does not hold}, for each cache SRC has (read
    before anything is written: a bad file stops the archive whole)."""
    out = {}
    for name in CACHES:
        new = read_rows(src / name, "SRC")
        if new:
            out[name] = new + [r for r in read_rows(dest / name, "DEST") if r not in new]
    return out


def merged_rows(new: list[dict[str, Any]], old: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """``new``, then the rows of ``old`` for other (arm, seed) pairs."""
    mine = {(r["arm"], r["seed"]) for r in new}
    return new + [r for r in old if (r["arm"], r["seed"]) not in mine]


def _name(run: Path, root: Path) -> str:
    rel = run.relative_to(root).as_posix()
    return rel if rel != "." else run.name


def _generation(run: Path) -> int:
    """The generation of a run's last checkpoint (-1: none readable)."""
    try:
        return int(load_checkpoint(run / CHECKPOINT)[1]["algo"]["generation"])
    except (CheckpointError, KeyError, TypeError, ValueError):
        return -1


def _decide(run: Path, there: Path, is_partial: bool, name: str) -> bool:
    """Whether ``run`` is copied over what DEST holds at ``there`` (False: DEST's is kept).
    A finished run replaces an unfinished one and keeps an equal one; an unfinished run
    replaces one that is less far; another config, or another result, is an error."""
    if RunDir.is_new(there):  # nothing there, or what a crash or a released lock left
        return True
    held = there / "config.toml"
    if not held.is_file() or held.read_bytes() != (run / "config.toml").read_bytes():
        raise ConfigError(
            f"DEST: {str(there)!r} holds a run of another config than {name!r}; allowed: a "
            "run of the same config, or remove it from DEST to archive this one"
        )
    there_done = is_finished_run(RunDir(there))
    if is_partial:  # DEST's finished run is ahead of it; of two unfinished, the further
        return not there_done and _generation(run) > _generation(there)
    if not there_done:
        return True
    if (there / "best.json").read_bytes() != (run / "best.json").read_bytes():
        raise ConfigError(
            f"DEST: {str(there)!r} holds another result of the run {name!r} (best.json "
            "differs); allowed: the same result, or remove it from DEST to archive this one"
        )
    return False


def _copy_run(run: Path, there: Path, *, with_checkpoint: bool) -> None:
    tmp = there.with_name(f".tmp-{there.name}")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    # the checkpoint before metrics.csv: a run still going syncs every row its checkpoint
    # counts on before it writes it, so the rows read after it cover it (resume drops the rest)
    if with_checkpoint:
        (tmp / CHECKPOINT).parent.mkdir()
        atomic_write_bytes(tmp / CHECKPOINT, (run / CHECKPOINT).read_bytes())
    else:
        save_elites(run, tmp)
    for f in ARCHIVED_FILES:
        if (run / f).is_file():
            atomic_write_bytes(tmp / f, (run / f).read_bytes())
    if there.exists():  # an unfinished run, or a less far one, that this one replaces
        shutil.rmtree(there)
    os.replace(tmp, there)


def _plan_top(src: Path, dest: Path, args: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """DEST's arguments and driver record after the merge (checked, not yet written)."""
    plan: dict[str, dict[str, Any]] = {}
    theirs = read_arguments(dest) if (dest / ARGUMENTS).is_file() else None
    if theirs is None and not vacant(dest):
        raise ConfigError(
            f"DEST: got {str(dest)!r}; allowed: a new or empty folder, or an archive of the "
            "same reproduction"
        )
    if theirs is None:
        plan[ARGUMENTS] = args
    else:
        same = [k for k in WHAT if k != "arms"]
        if any(theirs.get(k) != args.get(k) for k in same):
            got = ", ".join(f"{k} {args.get(k)!r}" for k in same)
            held = ", ".join(f"{k} {theirs.get(k)!r}" for k in same)
            raise ConfigError(
                f"DEST: got {str(dest)!r}, an archive of another reproduction ({held}); "
                f"allowed: the same reproduction as SRC ({got}), whatever its arms"
            )
        plan[ARGUMENTS] = {**theirs, "arms": _union(theirs.get("arms"), args.get("arms"))}
    record = src / _DRIVER_RECORD
    if record.is_file():
        mine = json.loads(record.read_text(encoding="utf-8"))
        held_path = dest / _DRIVER_RECORD
        if held_path.is_file():
            held = json.loads(held_path.read_text(encoding="utf-8"))
            if "arms" in held or "arms" in mine:
                held = {**held, "arms": _union(held.get("arms", []), mine.get("arms", []))}
            plan[_DRIVER_RECORD] = held
        else:
            plan[_DRIVER_RECORD] = mine
    return plan


def _union(a: list[str] | None, b: list[str] | None) -> list[str] | None:
    """Arms of both, in the order first seen (None: all arms, which holds any subset)."""
    if a is None or b is None:
        return None
    return [*a, *(x for x in b if x not in a)]

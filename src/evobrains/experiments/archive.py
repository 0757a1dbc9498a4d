"""Archive finished runs: their numbers without their checkpoints.

A finished run is its ``config.toml``, ``run.json``, ``best.json`` and ``metrics.csv`` (and
an arm run's ``result.json`` and ``examples.csv``): a few hundred KB, against the megabytes
of its checkpoint, which a finished run no longer needs. ``evobrains archive SRC DEST``
copies those files of every finished run under SRC (one run directory, or a reproduction
with all of its runs) to the same place under DEST, and merges them with what DEST holds, so
that the runs of one reproduction made in several places (machines, sessions, shards of
arms) come together in one folder that is small enough to keep or send:

- ``evobrains report DEST`` rebuilds its claims, figures and report from the runs there;
- a copy of DEST is a reproduction to continue: ``evobrains resume`` keeps the finished runs
  and starts the missing ones.

A run that is not finished is left out and named: without its checkpoint it could only
start again. A run that DEST already holds is kept when it is the same result (its
``config.toml`` and ``best.json`` byte-equal) and is an error otherwise: two results of one
config mean two versions of the code, and which to keep is the user's choice. Two
reproductions merge when they are the same one but for their arms (the same paper, seeds,
seed base, quick and variant); DEST's arguments then name the arms of both. Derived files
(claims, figures, the report) are not copied: they are rebuilt from the merged runs.

Each run's files are written into a temporary folder beside their place and renamed into
it, so a crash leaves a run archived whole or not at all.
"""

from __future__ import annotations

import json
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..params import ConfigError
from ..runs import RunDir
from ..runs.atomic import atomic_write_bytes, atomic_write_json, write_errors
from ..runs.lock import LOCK_NAME
from .reproduce import ARGUMENTS, WHAT, read_arguments

__all__ = ["ARCHIVED_FILES", "Archived", "archive", "finished_runs"]

# what a finished run is, for a reader and for `evobrains resume` (which keeps it)
ARCHIVED_FILES = (
    "config.toml",
    "run.json",
    "best.json",
    "metrics.csv",
    "result.json",
    "examples.csv",
)
# a reproduction's own file that names its runs' arms besides ARGUMENTS
_DRIVER_RECORD = "reproduce.json"


@dataclass
class Archived:
    """What one :func:`archive` call did, by run path relative to SRC."""

    copied: list[str] = field(default_factory=list)
    kept: list[str] = field(default_factory=list)  # DEST held the same result
    left_out: list[str] = field(default_factory=list)  # not finished

    def summary(self, dest: Path) -> str:
        text = (
            f"archived {len(self.copied) + len(self.kept)} finished runs in {dest} "
            f"({len(self.copied)} new, {len(self.kept)} already there)"
        )
        if self.left_out:
            text += f"; left out {len(self.left_out)} unfinished: {', '.join(self.left_out)}"
        return text


def _is_finished(rd: RunDir) -> bool:
    """run.json says finished, and the result it announces is there (a search's best.json,
    an arm run's result.json): both are written before run.json."""
    if not rd.is_run() or not (rd.best_path.is_file() or (rd.path / "result.json").is_file()):
        return False
    try:
        return rd.info().get("status") == "finished"
    except ValueError:
        return False


def finished_runs(root: Path) -> tuple[list[Path], list[Path]]:
    """The run directories under ``root`` (``root`` itself, for a run): finished, unfinished."""
    dirs = sorted(
        p.parent
        for p in root.rglob("config.toml")
        if not any(part.startswith(".tmp") or part.endswith(".tmp") for part in p.parts)
    )
    done = [d for d in dirs if _is_finished(RunDir(d))]
    return done, [d for d in dirs if d not in done]


def archive(src: str | Path, dest: str | Path) -> Archived:
    """Copy the numbers of every finished run under ``src`` to ``dest`` (see the module)."""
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
    done, unfinished = finished_runs(src)
    out = Archived(left_out=[_name(p, src) for p in unfinished])
    pairs = [(run, dest / run.relative_to(src)) for run in done]
    for run, there in pairs:  # every conflict is found before anything is written
        if _same_result(run, there) is False:
            raise ConfigError(
                f"DEST: {str(there)!r} holds another result of the run {_name(run, src)!r} "
                "(config.toml or best.json differ); allowed: the same result, or remove it "
                "from DEST to archive this one"
            )
    with write_errors(dest):
        for name, data in plan.items():
            atomic_write_json(dest / name, data)
        for run, there in pairs:
            if _same_result(run, there):
                out.kept.append(_name(run, src))
            else:
                _copy_run(run, there)
                out.copied.append(_name(run, src))
    return out


def _name(run: Path, root: Path) -> str:
    rel = run.relative_to(root).as_posix()
    return rel if rel != "." else run.name


def _same_result(run: Path, there: Path) -> bool | None:
    """None: DEST has no finished run there (an unfinished one is an error of its own)."""
    if not there.exists():
        return None
    if not _is_finished(RunDir(there)):
        raise ConfigError(
            f"DEST: {str(there)!r} holds an unfinished run; allowed: an archive, whose runs "
            "are all finished (archive into another folder, or finish that run first)"
        )
    return all(
        (run / f).read_bytes() == (there / f).read_bytes() for f in ("config.toml", "best.json")
    )


def _copy_run(run: Path, there: Path) -> None:
    tmp = there.with_name(f".tmp-{there.name}")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    for f in ARCHIVED_FILES:
        if (run / f).is_file():
            atomic_write_bytes(tmp / f, (run / f).read_bytes())
    if there.exists():  # an equal config's older copy was refused above; this is a rerun
        shutil.rmtree(there)
    os.replace(tmp, there)


def _plan_top(src: Path, dest: Path, args: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """DEST's arguments and driver record after the merge (checked, not yet written)."""
    plan: dict[str, dict[str, Any]] = {}
    theirs = read_arguments(dest) if (dest / ARGUMENTS).is_file() else None
    if theirs is None and dest.exists() and any(p.name != LOCK_NAME for p in dest.iterdir()):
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

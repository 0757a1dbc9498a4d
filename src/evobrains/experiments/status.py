"""What a run or a reproduction has done and what it has left: ``evobrains status DIR``.

A long reproduction (the strong Capi & Doya search: 20 runs an arm, about 20 core-minutes
each) is followed from its files alone. Read-only: no lock is taken, so it never blocks a
writer, and a writer never blocks it; ``metrics.csv`` may end in half a row, which is skipped.

Per run directory (``config.toml`` under DIR): its state, how far it is (generations of a
search, examples of an arm run) and the wall time its metrics record, from which a running
run's time left follows at its own pace. A run's state:

- ``finished``: run.json says so and its result is there (:meth:`RunDir.is_finished`);
- ``running``: its lock names a live process of this host (or any process of another host,
  which cannot be checked from here: a lock a kill left there reads as running too);
- ``stopped``: neither: a kill or a stop left it, and ``evobrains resume`` continues it;
- ``new``: a run the reproduction plans that has no directory yet (a driver that can list
  its runs from its recorded arguments: ``planned_runs(out_dir, arguments)``).

The time left is run time, summed over runs: a new run is counted at the mean wall time of
the finished runs of the same plan (the same config but for the seed), a running or stopped one
at its own pace (before a tenth of its way, at that mean less what it has run: its first
generations are mostly start-up; an arm run at no less than that, its rounds growing dearer
as it learns); divided by the recorded workers, and no less than the longest run left, it
gives an estimate of the wall time.
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from ..params import ConfigError
from ..runs.lock import lock_holder
from ..runs.rundir import RunDir
from .archive import finished_runs, is_finished_run, report_copy

__all__ = ["RunProgress", "run_progress", "status", "format_status"]


@dataclass(frozen=True)
class RunProgress:
    path: str  # relative to the directory asked about
    state: str  # finished, running, stopped or new
    done: int
    total: int | None
    unit: str  # generations or examples
    wall_s: float
    kind: str  # runs of one kind take about as long: one config but for the seed (_plan)

    @property
    def left_s(self) -> float | None:
        """Run time left at this run's own pace (None before its first row)."""
        if self.state == "finished":
            return 0.0
        if not self.total or self.done <= 0:
            return None
        return self.wall_s / self.done * max(self.total - self.done, 0)


def _last_row(path: Path) -> dict[str, str]:
    """The last whole row of a metrics.csv (a row another process is writing is skipped)."""
    text = path.read_text(encoding="utf-8") if path.is_file() else ""
    lines = text.splitlines()
    if not text.endswith("\n"):
        lines = lines[:-1]  # a row being written, cut anywhere (a field too)
    if not lines:
        return {}
    header = lines[0].split(",")
    for line in reversed(lines[1:]):
        parts = line.split(",")
        if len(parts) == len(header) and all(parts):
            return dict(zip(header, parts))
    return {}


def _plan(config: Any) -> tuple[int | None, str, str]:
    """(total, unit, kind) of a run's config: a search's generations, an arm run's examples.

    A kind is the whole config but its seed and description: runs of one arm of a
    reproduction differ in their seed alone, and two arms with the same algorithm, length
    and brain can take minutes against half an hour (the fixed world's against the
    changing one's). Its words name it, its digest tells kinds of the same words apart."""
    run = config.run
    plan = {k: v for k, v in config.to_dict().items() if k not in ("seed", "description")}
    digest = hashlib.sha256(json.dumps(plan, sort_keys=True, default=str).encode()).hexdigest()
    if hasattr(config, "active"):
        words = f"arm {run.method} {config.active.budget}"
        return int(config.active.budget), "examples", f"{words} {digest[:8]}"
    brain = getattr(config.sections.get("brain"), "name", "")
    words = f"{run.algorithm} {run.generations} {brain}"
    return int(run.generations), "generations", f"{words} {digest[:8]}"


def _running(path: Path) -> bool:
    holder = lock_holder(path)
    if not holder:
        return False
    if holder.get("host") != socket.gethostname():
        return True  # another machine's: cannot be checked from here
    try:
        os.kill(int(holder["pid"]), 0)
    except PermissionError:
        return True  # alive, another user's
    except (OSError, KeyError, ValueError, TypeError):
        return False
    return True


def run_progress(root: Path, path: Path, config: Any | None = None) -> RunProgress:
    """The progress of the run directory ``path`` (``config``: for a planned run not made)."""
    from ..runs.runner import load_run_config

    rel = path.relative_to(root).as_posix() if path != root else "."
    rd = RunDir(path)
    if config is None:
        config = load_run_config(rd)
    total, unit, kind = _plan(config)
    if not rd.is_run():
        return RunProgress(rel, "new", 0, total, unit, 0.0, kind)
    row = _last_row(rd.metrics_path)
    done = int(row.get("generation", row.get("examples", 0)) or 0)
    wall = float(row.get("wall_s", 0.0) or 0.0)
    if is_finished_run(rd):
        state = "finished"
        try:
            wall = float(rd.info().get("wall_s", wall))
        except ValueError:
            pass
    else:
        state = "running" if _running(path) else "stopped"
    return RunProgress(rel, state, done, total, unit, wall, kind)


def _planned(root: Path, args: dict[str, Any] | None) -> list[tuple[Any, Path]]:
    """The runs a reproduction's driver plans from its recorded arguments (none for a
    driver that cannot list them, or for a single run or a reproduction from before
    arguments.json: what is there)."""
    from . import reproduce as registry

    if args is None:
        return []
    try:
        planned = getattr(registry.driver(args["paper"]), "planned_runs", None)
    except ConfigError:  # a paper this version does not have: what is there
        return []
    return list(planned(root, args)) if planned else []


def _finished_paces(other: Path) -> dict[str, list[float]]:
    """The whole-run wall times of the finished runs under ``other``, by kind."""
    if not Path(other).is_dir():
        raise ConfigError(
            f"--pace-from: got {str(other)!r}; allowed: a run directory, a reproduction or an "
            "archive of one"
        )
    done, _ = finished_runs(Path(other))
    out: dict[str, list[float]] = {}
    for p in done:
        r = run_progress(Path(other), p)
        if r.state == "finished" and r.wall_s > 0:
            out.setdefault(r.kind, []).append(r.wall_s)
    return out


def status(path: str | Path, pace_from: tuple[str | Path, ...] = ()) -> dict[str, Any]:
    """Every run under ``path`` (``path`` itself, for a run) and the planned ones not made
    yet, with counts and the time left (module docstring). ``pace_from``: other
    reproductions or archives whose finished runs price the runs of the same kind here that
    have no pace of their own (a reproduction before its first run ends: its core-hours
    before it starts)."""
    root = Path(path)
    if not root.is_dir():
        raise ConfigError(f"DIR: got {str(root)!r}; allowed: a run directory or a reproduction")
    done, unfinished = finished_runs(root)  # copies being written beside their place: none
    found = sorted(p for p in [*done, *unfinished] if not report_copy(p))
    runs = {p: run_progress(root, p) for p in found}
    from .reproduce import read_arguments

    args = read_arguments(root)  # None: a single run, or a reproduction without them
    for config, p in _planned(root, args):
        if p not in runs:
            runs[p] = run_progress(root, p, config)
    if not runs:
        raise ConfigError(
            f"DIR: got {str(root)!r}, which holds no run; allowed: a run directory or a "
            "reproduction (folders with config.toml)"
        )
    rows = sorted(runs.values(), key=lambda r: r.path)
    counts = {s: sum(r.state == s for r in rows) for s in ("finished", "running", "stopped", "new")}
    pace: dict[str, list[float]] = {}  # whole-run wall times, by kind
    for r in rows:
        if r.state == "finished" and r.wall_s > 0:
            pace.setdefault(r.kind, []).append(r.wall_s)
    projected: dict[str, list[float]] = {}  # a kind none of whose runs has finished yet
    for r in rows:
        if r.state in ("running", "stopped") and r.left_s is not None and r.kind not in pace:
            projected.setdefault(r.kind, []).append(r.wall_s + r.left_s)
    borrowed: dict[str, list[float]] = {}
    for other in pace_from:
        for kind, walls in _finished_paces(Path(other)).items():
            borrowed.setdefault(kind, []).extend(walls)
    borrowed = {k: v for k, v in borrowed.items() if any(r.kind == k for r in rows)}
    pace = {**borrowed, **projected, **pace}
    left, longest, unknown = 0.0, 0.0, 0
    for r in rows:
        if r.state == "finished":
            continue
        est = r.left_s
        whole = sum(pace[r.kind]) / len(pace[r.kind]) if pace.get(r.kind) else None
        early = r.total is not None and r.done < 0.1 * r.total  # its pace: start-up, mostly
        if r.state == "new" or est is None or (early and whole is not None):
            est = None if whole is None else max(whole - r.wall_s, 0.0)
        elif r.unit == "examples" and whole is not None:
            est = max(est, whole - r.wall_s)  # an arm run's rounds grow dearer as it learns
        if est is None:
            unknown += 1
        else:
            left += est
            longest = max(longest, est)
    workers = int((args or {}).get("workers") or 0)
    return {
        "dir": str(root),
        "counts": counts,
        "runs": [asdict(r) | {"left_s": r.left_s} for r in rows],
        "left_s": left,
        "longest_left_s": longest,
        "left_unknown": unknown,
        "workers": workers,
        "paced_from": [str(p) for p in pace_from],
        "borrowed_kinds": len(borrowed),
    }


def _hours(s: float) -> str:
    if s < 60:
        return f"{s:.0f} s"
    return f"{s / 3600:.1f} h" if s >= 3600 else f"{s / 60:.0f} min"


def format_status(st: dict[str, Any], *, all_runs: bool = False) -> str:
    """The status as lines: counts, the unfinished runs (every run with ``all_runs``), and
    the time left."""
    c = st["counts"]
    lines = [
        f"{st['dir']}: {c['finished']} finished, {c['running']} running, "
        f"{c['stopped']} stopped, {c['new']} not started ({sum(c.values())} runs)"
    ]
    for r in st["runs"]:
        if r["state"] == "finished" and not all_runs:
            continue
        total = r["total"] if r["total"] is not None else "?"
        if r["state"] == "new":
            lines.append(f"  {'new':<8} {r['path']}: {total} {r['unit']}")
            continue
        share = f" ({100 * r['done'] / r['total']:.1f} %)" if r["total"] else ""
        left = "" if r["left_s"] in (None, 0.0) else f", {_hours(r['left_s'])} left at its pace"
        lines.append(
            f"  {r['state']:<8} {r['path']}: {r['done']}/{total} {r['unit']}{share}, "
            f"{_hours(r['wall_s'])} run{left}"
        )
    if c["running"] + c["stopped"] + c["new"]:
        lines.append(_time_left(st))
    return "\n".join(lines)


def _time_left(st: dict[str, Any]) -> str:
    if st["left_s"] == 0 and st["left_unknown"]:
        return f"run time left: not known yet (no pace for {st['left_unknown']} runs)"
    text = f"run time left: about {_hours(st['left_s'])} (core time: one run per core)"
    if st["workers"] > 1:  # no sooner than the longest run left can end
        wall = max(st["left_s"] / st["workers"], st["longest_left_s"])
        text += f" (about {_hours(wall)} on {st['workers']} workers)"
    if st["left_unknown"]:  # what the estimate leaves out, after it: not read as the total
        text += f", and {st['left_unknown']} runs of no known pace yet"
    if st.get("borrowed_kinds"):
        text += (
            f"; {st['borrowed_kinds']} kinds of run priced at the pace of the same kind in "
            + ", ".join(st["paced_from"])
        )
    return text

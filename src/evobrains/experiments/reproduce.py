"""The ``reproduce`` registry: a paper name -> the package that reproduces it.

A paper's package (``experiments/<paper>/``: ``driver``, ``claims``, ``figures``, ``explain``)
exports ``reproduce(out_dir, *, seeds, seed_base, quick, backend, progress, address, workers)
-> list[Claim]``, which writes its run directories, figures, ``claims.json`` and
``report.html`` under ``out_dir``, and ``build_report(out_dir)``, which rebuilds them from the
runs. Seeds default per paper (``DEFAULT_SEEDS``, ``QUICK_SEEDS``). ``address`` and
``workers`` are the Ray cluster's, for ``backend="ray"``.

Reproductions are resumable. :func:`reproduce` records its arguments (``arguments.json``: paper,
seeds, seed base, quick, variant, arms, and where it runs) before any work, and holds the
directory's lock (:mod:`evobrains.runs.lock`) while it writes; :func:`resume` (``evobrains
resume DIR``) calls the driver again with the recorded arguments, and so does
:func:`reproduce` on a directory that holds the same reproduction. A driver's ``reproduce``
must therefore continue what it finds: ``run_jobs`` keeps finished runs and resumes the
others; the zhang-arm driver keeps each method run whose ``run.json`` is written.

A driver may list the runs it makes from its recorded arguments, ``planned_runs(out_dir,
arguments) -> [(config, run_dir)]``, so that ``evobrains status`` counts the runs not started
yet. A driver may also offer named variants: a ``VARIANTS`` mapping (the names ``--variant``
takes) and a ``variant`` keyword on its ``reproduce``, and ``ALIASES`` (alias -> variant name),
recorded as the variant they name. ``variant`` is passed on only to such drivers; for any other
it is an error, as is a name the driver does not know. A driver with variant files (capi-doya-2005)
offers ``read_variant_file(arg) -> (name, record)`` (``--variant-file``: a name of its own files,
record None, or a user's file, whose record, recorded as ``variant_file`` in ``arguments.json``,
is passed on as ``variant_file``, so a resumed reproduction needs the file no more),
``variant_names()`` (every name a recorded reproduction may hold) and ``variant_table()``
(``evobrains variants``).
"""

from __future__ import annotations

import importlib
import inspect
import json
import sys
from pathlib import Path
from typing import Any

from ..evaluate.ray_backend import ClusterLost
from ..params import ConfigError, suggest
from ..runs import RunStopped
from ..runs.atomic import WriteFailed, atomic_write_json
from ..runs.lock import DirectoryLock, vacant

__all__ = [
    "ARGUMENTS",
    "REPRODUCERS",
    "build_report",
    "format_variants",
    "is_reproduction",
    "read_arguments",
    "reproduce",
    "resume",
    "variant_rows",
    "variants",
]

ARGUMENTS = "arguments.json"
ARGUMENTS_FORMAT = "evobrains-reproduction"
# these decide the results (compare: the other reproduction the report shows beside this one)
WHAT = ("paper", "seeds", "seed_base", "quick", "variant", "variant_file", "arms", "compare")

REPRODUCERS = {
    "capi-doya-2005": "evobrains.experiments.capi_doya_2005",
    "zhang-arm": "evobrains.experiments.zhang_arm",
    "zhang-transport": "evobrains.experiments.zhang_transport",
}


def driver(paper: str) -> Any:
    if paper not in REPRODUCERS:
        raise ConfigError(
            f"PAPER: got {paper!r}{suggest(paper, list(REPRODUCERS))}; "
            f"allowed: {', '.join(REPRODUCERS)}"
        )
    try:
        return importlib.import_module(REPRODUCERS[paper])
    except ModuleNotFoundError as e:
        if e.name == REPRODUCERS[paper]:
            raise ConfigError(f"PAPER: {paper!r} is not available in this version") from None
        raise


def reproduce(
    paper: str,
    out_dir: str | Path,
    *,
    seeds: int | None = None,
    seed_base: int = 0,
    quick: bool = False,
    backend: str = "local",
    progress: bool = True,
    variant: str | None = None,
    arms: list[str] | None = None,
    compare: str | None = None,
    address: str = "",
    workers: int = 0,
    variant_file: str | None = None,
) -> list:
    """Reproduce ``paper`` into ``out_dir``; its claims.

    ``out_dir``: a new or empty directory, or one that holds the same reproduction (the same
    paper, seeds, seed base, quick, variant and arms), which is then continued as
    :func:`resume` would. ``backend``: 'local' or 'ray' (whole runs side by side on the Ray
    cluster at ``address``, 'auto' or HOST:PORT, '' = a local Ray instance with ``workers``
    CPUs, 0 = all). ``variant_file``: instead of ``variant``, a variant file, by name or path
    (a driver with variant files).
    """
    mod = driver(paper)
    what = _what(mod, paper, seeds, seed_base, quick, variant, arms, compare, variant_file)
    out = Path(out_dir)
    if not vacant(out) and read_arguments(out) is None:  # checked before the lock writes
        raise ConfigError(
            f"--out: got {str(out)!r}; allowed: a new or empty directory, or a reproduction "
            "to continue"
        )
    where = {"backend": backend, "address": address, "workers": workers}
    return _run(mod, out, what, where, progress=progress)


def resume(
    out_dir: str | Path,
    *,
    backend: str | None = None,
    address: str | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> list:
    """Continue the reproduction in ``out_dir`` with the arguments it recorded: finished runs
    are kept, unfinished ones resume from their checkpoints, missing ones start; then the
    re-measurement, claims and report. ``backend``, ``address``, ``workers``: where to run
    (default: as recorded); they never change a result."""
    out = Path(out_dir)
    args = read_arguments(out)
    if args is None:
        raise ConfigError(
            f"reproduction directory: got {str(out)!r}; allowed: a folder made by "
            f"`evobrains reproduce` (with {ARGUMENTS})"
        )
    what = {k: args.get(k) for k in WHAT}
    mod = driver(what["paper"])
    where = {
        "backend": backend or args.get("backend", "local"),
        "address": args.get("address", "") if address is None else address,
        "workers": args.get("workers", 0) if workers is None else workers,
    }
    return _run(mod, out, what, where, progress=progress)


def build_report(out_dir: str | Path, *, progress: bool = False,
                 compare: str | None = None) -> Any:  # fmt: skip
    """Rebuild a reproduction's claims, figures and report.html, holding its lock;
    ``progress``: show the steps that take minutes, for a driver that has them; ``compare``:
    another reproduction to show beside this one, for a driver that compares."""
    out = Path(out_dir)
    args = read_arguments(out)
    if not (out / "reproduce.json").is_file():
        raise ConfigError(
            f"reproduction directory: got {str(out)!r}; it has no runs to report yet "
            f"(continue it with `evobrains resume {out}`)"
        )
    paper = (args or json.loads((out / "reproduce.json").read_text(encoding="utf-8")))["paper"]
    mod = driver(paper)
    takes = inspect.signature(mod.build_report).parameters
    if compare and "compare" not in takes:
        raise ConfigError(f"--compare: got {compare!r}; allowed: only for a reproduction that "
                          f"compares (not {paper})")  # fmt: skip
    extra = {"progress": progress} if "progress" in takes else {}
    if compare:
        extra["compare"] = compare
    with DirectoryLock(out, what="reproduction directory"):
        try:
            return mod.build_report(out, **extra)
        except WriteFailed as e:
            e.then = e.then or f"free space (or make it writable), then `evobrains report {out}`"
            raise


def is_reproduction(path: str | Path) -> bool:
    return (Path(path) / ARGUMENTS).is_file() or (Path(path) / "reproduce.json").is_file()


def read_arguments(out: Path) -> dict[str, Any] | None:
    """The arguments a reproduction recorded when it started (None: there are none)."""
    path = Path(out) / ARGUMENTS
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except ValueError:
        data = None
    if not isinstance(data, dict) or data.get("format") != ARGUMENTS_FORMAT:
        raise ConfigError(f"{path}: not the arguments of an evobrains reproduction")
    return data


def _what(
    mod: Any,
    paper: str,
    seeds: int | None,
    seed_base: int,
    quick: bool,
    variant: str | None,
    arms: list[str] | None,
    compare: str | None = None,
    variant_file: str | None = None,
) -> dict[str, Any]:
    """The arguments that decide a reproduction's results, checked and made explicit."""
    if seeds is None:
        seeds = getattr(mod, "QUICK_SEEDS", 2) if quick else getattr(mod, "DEFAULT_SEEDS", 3)
    if seeds < 1:
        raise ConfigError(f"--seeds: got {seeds}; allowed: an integer >= 1")
    if seed_base < 0:
        raise ConfigError(f"--seed-base: got {seed_base}; allowed: an integer >= 0")
    record = None
    if variant_file is not None:
        if variant is not None:
            raise ConfigError(
                f"--variant-file: got {variant_file!r} with --variant {variant!r}; "
                "allowed: one of the two"
            )
        if not hasattr(mod, "read_variant_file"):
            raise ConfigError(
                f"--variant-file: got {variant_file!r}; allowed: none ({paper} "
                "has no variant files)"
            )
        variant, record = mod.read_variant_file(variant_file)
    elif variant is not None:
        # an alias is recorded as the variant it names, so a reproduction reads (and
        # continues) the same whichever name started it
        variant = getattr(mod, "ALIASES", {}).get(check_variant(mod, paper, variant), variant)
    elif variants(mod):  # the driver's default, named: `--variant paper` is the same run
        default = inspect.signature(mod.reproduce).parameters["variant"].default
        variant = default if isinstance(default, str) else None
    if arms is not None:
        if "arms" not in inspect.signature(mod.reproduce).parameters:
            got = ",".join(arms)
            raise ConfigError(f"--arms: got {got!r}; allowed: none ({paper} has no arms)")
        arms = list(arms)
    if compare is not None and "compare" not in inspect.signature(mod.reproduce).parameters:
        raise ConfigError(f"--compare: got {compare!r}; allowed: none ({paper} compares none)")
    return {
        "paper": paper,
        "seeds": int(seeds),
        "seed_base": int(seed_base),
        "quick": bool(quick),
        "variant": variant,
        "variant_file": record,
        "arms": arms,
        "compare": compare,
    }


def _describe(what: dict[str, Any]) -> str:
    shown = [k for k in WHAT if what.get(k) is not None and k != "variant_file"]
    return ", ".join(f"{k} {what[k]}" for k in shown)


def _run(
    mod: Any, out: Path, what: dict[str, Any], where: dict[str, Any], *, progress: bool
) -> list:
    with DirectoryLock(out, what="reproduction directory"):
        before = read_arguments(out)  # again, under the lock: another writer may have ended
        if before is not None:
            recorded = {k: before.get(k) for k in WHAT}
            if recorded != what:
                raise ConfigError(
                    f"--out: got {str(out)!r}, which holds another reproduction "
                    f"({_describe(recorded)}); allowed: a new or empty directory, or the same "
                    f"reproduction (`evobrains resume {out}` continues it)"
                )
            if progress:
                print(f"{what['paper']}: continuing {out} ({_describe(what)})", file=sys.stderr)
        elif not vacant(out):
            raise ConfigError(f"--out: got {str(out)!r}; allowed: a new or empty directory")
        atomic_write_json(
            out / ARGUMENTS, {"format": ARGUMENTS_FORMAT, "version": 1, **what, **where}
        )
        extra: dict[str, Any] = {}
        if what["variant"] is not None:
            extra["variant"] = what["variant"]
        for key in ("variant_file", "arms", "compare"):
            if what.get(key) is not None:
                extra[key] = tuple(what[key]) if key == "arms" else what[key]
        try:
            return mod.reproduce(
                out,
                seeds=what["seeds"],
                seed_base=what["seed_base"],
                quick=what["quick"],
                progress=progress,
                **where,
                **extra,
            )
        except WriteFailed as e:
            e.then = (
                "every finished run and the last checkpoint of the others are kept: free "
                f"space (or make it writable), then `evobrains resume {out}`"
            )
            raise
        except (ClusterLost, RunStopped) as e:
            raise type(e)(f"{e}; continue the reproduction with: evobrains resume {out}") from None
        except ConfigError:
            # the driver refused its arguments before any work: record nothing of them
            if before is None and vacant(out, also=(ARGUMENTS,)):
                (out / ARGUMENTS).unlink(missing_ok=True)
            raise


def variants(mod: Any) -> tuple[str, ...]:
    """The variant names a driver module offers (empty: it takes no ``variant``)."""
    if "variant" not in inspect.signature(mod.reproduce).parameters:
        return ()
    return tuple(getattr(mod, "VARIANTS", {}))


def check_variant(mod: Any, paper: str, variant: str) -> str:
    """``variant``, if the driver offers it by that name or by an alias (``ALIASES``: alias
    -> variant); else one clear error naming both."""
    names = tuple(dict.fromkeys((*variants(mod), *getattr(mod, "ALIASES", {}))))
    if not names:
        raise ConfigError(f"--variant: got {variant!r}; allowed: none ({paper} has no variants)")
    if variant in names:
        return variant
    if variant in getattr(mod, "variant_names", tuple)():  # one of the study's other files
        raise ConfigError(
            f"--variant: got {variant!r}; allowed: {', '.join(names)} (the variant {variant} "
            f"runs by --variant-file {variant}; evobrains variants {paper} lists them all)"
        )
    raise ConfigError(
        f"--variant: got {variant!r}{suggest(variant, list(names))}; allowed: {', '.join(names)}"
    )


def variant_rows(paper: str) -> list[dict[str, str]]:
    """``evobrains variants PAPER``: one row per variant (name, how to run it, episodes a
    run where the driver tells, note)."""
    mod = driver(paper)
    if hasattr(mod, "variant_table"):
        return mod.variant_table()
    if not variants(mod):
        raise ConfigError(f"PAPER: got {paper!r}; allowed: a paper with variants (not {paper})")
    notes = {k: v.get("note", "") if isinstance(v, dict) else "" for k, v in mod.VARIANTS.items()}
    return [
        {"name": k, "run": f"--variant {k}", "episodes": "", "note": n} for k, n in notes.items()
    ]


def format_variants(paper: str) -> str:
    """:func:`variant_rows` as lines: name, episodes a run, how to run it, note."""
    rows = variant_rows(paper)
    width = {k: max(len(r[k]) for r in rows) for k in ("name", "episodes", "run")}
    return "\n".join(
        f"{r['name']:<{width['name']}}  {r['episodes']:<{width['episodes']}}  "
        f"{r['run']:<{width['run']}}  {r['note']}".rstrip()
        for r in rows
    )

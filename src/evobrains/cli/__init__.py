"""The ``evobrains`` command: a thin layer over the library.

Every command is a call a user could make from Python. Bad input is one line on stderr and
exit status 2, without a traceback, and nothing half-written is left behind; so is a directory
that another process is writing (one writer at a time). A stopped run (Ctrl-C) exits 130, a
lost Ray cluster 75 and a refused write (full disk, read-only) 74, all with the last checkpoint
kept: `evobrains resume DIR` (a run or a reproduction) continues (docs/guarantees.md).
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
from pathlib import Path
from typing import Any

from ..bench import BENCHES
from ..bench.machine import cpu_info
from ..params import ConfigError
from .parser import command_parser

__all__ = ["main"]


def _evaluation_overrides(args: argparse.Namespace) -> list[str]:
    given = {"backend": args.backend or None, "address": args.address or None}
    given["workers"] = args.workers
    return [f"evaluation.{k}={json.dumps(v)}" for k, v in given.items() if v is not None]


def _default_out(name: str) -> Path:
    """runs/NAME, or the first of runs/NAME-2, runs/NAME-3, ... that does not exist."""
    base = Path("runs") / name
    path, k = base, 2
    while path.exists():
        path = base.with_name(f"{base.name}-{k}")
        k += 1
    return path


def cmd_presets(args: argparse.Namespace) -> int:
    import tomllib

    from ..config import preset_names, preset_path

    names = preset_names()
    width = max(len(n) for n in names)
    for name in names:
        data = tomllib.loads(preset_path(name).read_text(encoding="utf-8"))
        print(f"{name:<{width}}  {data.get('description', '')}")
    return 0


def _report_run(run_dir: Path) -> None:
    """The run report, when the run's config asks for it (``traces``)."""
    from ..config import ArmConfig
    from ..report import build_run_report
    from ..runs import RunDir, load_run_config

    config = load_run_config(RunDir(run_dir))
    if isinstance(config, ArmConfig) or config.run.traces:
        build_run_report(run_dir)


def _print_active(result: Any, run_dir: Path) -> None:
    last = result.rounds[-1]
    print(
        f"{result.method}: hand error {last['hand_error_mm']:.1f} mm, bit error "
        f"{last['bit_error_rate']:.3f} after {last['examples']} examples, {result.queries} "
        f"teacher queries, {result.wall_s:.1f} s -> {run_dir}"
    )


def cmd_run(args: argparse.Namespace) -> int:
    from ..config import ArmConfig, load_config
    from ..runs import run_active, run_experiment

    overrides = [*args.overrides, *_evaluation_overrides(args)]
    config = load_config(args.config, overrides, seed=args.seed)
    name = f"{Path(args.config).stem}-seed{config.run.seed}"
    out = Path(args.out) if args.out else _default_out(name)
    if isinstance(config, ArmConfig):  # an active-learning run: rounds, not generations
        active = run_active(config, out, progress="quiet" if args.quiet else "auto")
        if not args.no_report:
            _report_run(out)
        if not args.quiet:
            _print_active(active, out)
        return 0
    result = run_experiment(config, out, progress="quiet" if args.quiet else "auto")
    if not args.no_report:
        _report_run(result.run_dir)
    if not args.quiet:
        print(
            f"best fitness {result.best_fitness:.6g} after {result.generations} generations, "
            f"{result.evaluations} evaluations, {result.wall_s:.1f} s -> {result.run_dir}"
        )
    return 0


def cmd_resume(args: argparse.Namespace) -> int:
    from ..experiments.reproduce import is_reproduction
    from ..experiments.reproduce import resume as resume_reproduction
    from ..runs import resume_active, resume_run

    if args.generations is not None and (is_reproduction(args.dir)
                                         or _is_active_run(Path(args.dir))):  # fmt: skip
        raise ConfigError(
            f"--generations: got {args.generations} for {args.dir!r}; allowed: only with a "
            "search's run directory (a reproduction's runs are continued one at a time: "
            "evobrains resume DIR/runs/RUN --generations N)"
        )
    if is_reproduction(args.dir):
        claims = resume_reproduction(
            args.dir,
            backend=args.backend,
            address=args.address,
            workers=_workers(args),
            progress=not args.quiet,
        )
        _print_claims(claims, Path(args.dir))
        return 0
    if _is_active_run(Path(args.dir)):
        if args.backend or args.address or args.workers is not None:
            raise ConfigError(
                "--backend/--address/--workers: allowed: none for an arm run (it runs here, "
                "on one core)"
            )
        active = resume_active(args.dir, progress="quiet" if args.quiet else "auto")
        _report_run(Path(args.dir))
        if not args.quiet:
            _print_active(active, Path(args.dir))
        return 0
    overrides = {}
    if args.address:
        overrides["address"] = args.address
    if args.workers is not None:
        overrides["workers"] = args.workers
    result = resume_run(
        args.dir,
        progress="quiet" if args.quiet else "auto",
        backend=args.backend,
        overrides=overrides,
        generations=args.generations,
    )
    _report_run(result.run_dir)
    if not args.quiet:
        print(
            f"best fitness {result.best_fitness:.6g} after {result.generations} generations "
            f"-> {result.run_dir}"
        )
    return 0


def _is_active_run(path: Path) -> bool:
    """Whether ``path`` holds an arm run (its config.toml says ``task = "arm"``)."""
    from ..config import ArmConfig
    from ..runs import RunDir, load_run_config

    rd = RunDir(path).require()
    return isinstance(load_run_config(rd), ArmConfig)


def cmd_report(args: argparse.Namespace) -> int:
    from ..experiments.reproduce import build_report, is_reproduction

    path = Path(args.dir)
    if is_reproduction(path):
        build_report(path, progress=not args.quiet, compare=args.compare)
        out = path / "report.html"
    elif args.compare:
        raise ConfigError(f"--compare: got {args.compare!r} for {args.dir!r}; allowed: only "
                          "with a reproduction directory")  # fmt: skip
    else:
        from ..report import build_run_report

        out = build_run_report(path)
    print(out)
    return 0


def cmd_archive(args: argparse.Namespace) -> int:
    from ..experiments.archive import archive

    dest = Path(args.dest)
    print(archive(args.src, dest, unfinished=args.unfinished).summary(dest))
    return 0


def cmd_status(args: argparse.Namespace) -> int:
    from ..experiments.status import format_status, status

    st = status(args.dir, tuple(args.pace_from))
    print(json.dumps(st, indent=1) if args.json else format_status(st, all_runs=args.all))
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from ..experiments.reproduce import reproduce

    out = Path(args.out) if args.out else _default_out(args.paper)
    claims = reproduce(
        args.paper,
        out,
        seeds=args.seeds,
        seed_base=args.seed_base,
        quick=args.quick,
        backend=args.backend or "local",
        progress=not args.quiet,
        variant=args.variant,
        variant_file=args.variant_file,
        arms=None if args.arms is None else tuple(a.strip() for a in args.arms.split(",")),
        compare=args.compare,
        address=args.address or "",
        workers=_workers(args),
    )
    _print_claims(claims, out)
    return 0


def cmd_variants(args: argparse.Namespace) -> int:
    from ..experiments.reproduce import format_variants

    print(format_variants(args.paper))
    return 0


def _workers(args: argparse.Namespace) -> int:
    """``--workers``, or by default on the local backend one process per core (whole runs side
    by side), on Ray 0 (all the cluster's CPUs)."""
    if args.workers is not None:
        return args.workers
    return 0 if args.backend == "ray" else (os.cpu_count() or 1)


def _print_claims(claims: list, out: Path) -> None:
    held = sum(c.passed for c in claims)
    if not claims:  # "0/0 claims hold" would read as a verdict
        print(f"no claim measured yet (their arms are not all run or finished) -> "
              f"{out / 'report.html'}")  # fmt: skip
        return
    print(f"{held}/{len(claims)} claims hold -> {out / 'report.html'}")
    for c in claims:
        print(f"  [{'holds' if c.passed else 'fails'}] {c.id}: {c.claim}")


def _bench_entries(name: str, out: dict) -> dict:
    """Flatten a bench module's result: one entry per brain, plus the run's settings."""
    if name == "foraging":
        entries = dict(out["brains"])
        entries["foraging_settings"] = {k: v for k, v in out.items() if k != "brains"}
        return entries
    if name == "transport":
        k, b = out["multinet_kernel"], out["dense_baseline"]
        return {
            "multinet": {
                "robot_steps_per_s": k["robot_steps_per_s"],
                "baseline_robot_steps_per_s": b["robot_steps_per_s"],
                "speedup": out["ratio"],
                "robot_steps": out["robot_steps"],
                "threads": out["threads"],
            }
        }
    return {name: out}


def cmd_bench(args: argparse.Namespace) -> int:
    import contextlib
    import io

    from ..report.html import environment

    names = [args.only] if args.only else list(BENCHES)
    result: dict = {}
    for name in names:
        try:
            mod = importlib.import_module(BENCHES[name])
        except ModuleNotFoundError as e:
            if e.name == BENCHES[name]:
                continue
            raise
        if args.json:  # one JSON object on stdout: keep the module's own lines off it
            with contextlib.redirect_stdout(io.StringIO()):
                out = mod.run(json=False, quick=args.quick)
        else:
            out = mod.run(json=False, quick=args.quick)
        result.update(_bench_entries(name, out))
    env = environment()
    result["machine"] = {
        "platform": env["platform"],
        "processor": env["processor"],
        "cpus": os.cpu_count(),
        "cpu": cpu_info(),
        "numba": env["numba"],
    }
    if args.json:
        print(json.dumps(result))
    return 0


COMMANDS = {
    "presets": cmd_presets,
    "run": cmd_run,
    "resume": cmd_resume,
    "report": cmd_report,
    "archive": cmd_archive,
    "status": cmd_status,
    "reproduce": cmd_reproduce,
    "variants": cmd_variants,
    "bench": cmd_bench,
}


EXIT_CLOSED_PIPE = 141  # 128 + SIGPIPE, what a shell reports for a reader that left


def _stdout_closed() -> bool:
    """Whether stdout is a pipe whose reader has gone (poll's POLLERR on its write end)."""
    import select

    try:
        poll = select.poll()
        poll.register(sys.stdout.fileno(), select.POLLOUT)
        return any(ev & (select.POLLERR | select.POLLHUP) for _, ev in poll.poll(0))
    except (AttributeError, OSError, ValueError):  # no poll (Windows), no file descriptor
        return False


def main(argv: list[str] | None = None) -> int:
    from ..evaluate.ray_backend import EXIT_CLUSTER_LOST, ClusterLost
    from ..runs.atomic import EXIT_WRITE_FAILED, WRITE_ERRNOS, WriteFailed
    from ..runs.checkpoint import CheckpointError
    from ..runs.runner import RunStopped

    args = command_parser(__doc__.splitlines()[0]).parse_args(argv)
    try:
        code = COMMANDS[args.command](args)
        sys.stdout.flush()  # a closed pipe fails here, inside the handlers, not at exit
        return code
    except (ConfigError, CheckpointError) as e:
        print(f"evobrains: error: {e}", file=sys.stderr)
        return 2
    except ClusterLost as e:  # the run is checkpointed; `evobrains resume` continues it
        print(f"evobrains: error: {e}", file=sys.stderr)
        return EXIT_CLUSTER_LOST
    except WriteFailed as e:  # a full disk, a quota, a read-only or forbidden folder
        print(f"evobrains: error: {e}", file=sys.stderr)
        return EXIT_WRITE_FAILED
    except BrokenPipeError:  # `evobrains status DIR | head`: the reader has what it wanted
        if not _stdout_closed():  # a worker's or a socket's pipe is an error
            raise
        # stdout's buffer would fail again at exit; point it at /dev/null (Python's advice)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_CLOSED_PIPE
    except OSError as e:  # the same refusal from a write outside evobrains' own writers
        if e.errno not in WRITE_ERRNOS:
            raise
        print(f"evobrains: error: {WriteFailed(e.filename or '?', e)}", file=sys.stderr)
        return EXIT_WRITE_FAILED
    except RunStopped as e:
        print(f"evobrains: {e}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("evobrains: interrupted", file=sys.stderr)
        return 130

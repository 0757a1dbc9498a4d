"""The ``evobrains`` command line's arguments: one subcommand a verb, each flag with its help.

Usage errors are one line on stderr and exit status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import sys

from ..bench import BENCHES

__all__ = ["command_parser"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's usage errors: exit 2, one line
        self.print_usage(sys.stderr)
        print(f"evobrains: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def command_parser(description: str) -> argparse.ArgumentParser:
    """The parser of every subcommand (``description``: the first line of ``evobrains -h``)."""
    p = _Parser(prog="evobrains", description=description)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    sub.add_parser("presets", help="list presets with one-line descriptions")

    run = sub.add_parser("run", help="run a preset or a TOML config")
    run.add_argument("config", help="preset name or path to a .toml file")
    run.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a key (section.key for tables)",
    )
    run.add_argument("--seed", type=int, default=None)
    run.add_argument("--out", default=None, help="run directory (default runs/NAME-seedS)")
    _backend_args(run)
    run.add_argument("--quiet", action="store_true", help="no progress output")
    run.add_argument("--no-report", action="store_true", help="skip report.html")

    res = sub.add_parser("resume", help="continue a stopped or killed run or reproduction")
    res.add_argument("dir")
    res.add_argument("--backend", choices=("local", "ray"), default=None)
    res.add_argument("--address", default=None)
    res.add_argument("--workers", type=int, default=None)
    res.add_argument(
        "--generations",
        type=int,
        metavar="N",
        help="continue the run, finished or not, to N generations in all: the run a config "
        "with generations = N makes (only algorithms that never read their total)",
    )
    res.add_argument("--quiet", action="store_true")

    rep = sub.add_parser("report", help="(re)build figures and DIR/report.html")
    rep.add_argument("dir")
    rep.add_argument("--quiet", action="store_true", help="no progress on the long steps")
    rep.add_argument(
        "--compare",
        help="capi-doya-2005: another reproduction directory whose searches the report shows "
        "beside this one's from now on (recorded in DIR/reproduce.json)",
    )

    arc = sub.add_parser(
        "archive",
        help="copy the finished runs of a run or reproduction without their checkpoints, "
        "merging with what DEST holds (`evobrains report DEST` reads them; a copy of DEST "
        "resumes)",
    )
    arc.add_argument("src", help="a run directory, or a reproduction")
    arc.add_argument("dest", help="a new folder, or an archive of the same reproduction")
    arc.add_argument(
        "--unfinished",
        action="store_true",
        help="the unfinished runs too, whole, with their last checkpoint (a copy of DEST "
        "resumes them)",
    )

    stp = sub.add_parser(
        "status",
        help="what a run or reproduction has done and has left: each run's state and "
        "progress, and the time left (read-only: never blocks a writer)",
    )
    stp.add_argument("dir")
    stp.add_argument("--all", action="store_true", help="list the finished runs too")
    stp.add_argument("--json", action="store_true", help="print one JSON object")
    stp.add_argument(
        "--pace-from",
        action="append",
        default=[],
        metavar="DIR",
        help="price runs of no pace yet at the pace of the same kind of run finished in DIR "
        "(another reproduction or an archive; repeatable)",
    )

    rp = sub.add_parser("reproduce", help="reproduce a paper's experiments and claims")
    rp.add_argument("paper", help="capi-doya-2005, zhang-arm or zhang-transport")
    rp.add_argument("--seeds", type=int, default=None)
    rp.add_argument("--seed-base", type=int, default=0)
    rp.add_argument("--out", default=None)
    rp.add_argument("--quick", action="store_true", help="a small budget for smoke tests")
    rp.add_argument(
        "--variant",
        help="capi-doya-2005: paper (default), strong (the strongest search measured); "
        "zhang-arm: fair (default), as-read; zhang-transport: paper (default), saturating-s",
    )
    rp.add_argument(
        "--variant-file",
        metavar="NAME_OR_PATH",
        help="capi-doya-2005: another of its variants, by name (`evobrains variants "
        "capi-doya-2005` lists them), or a variant file of your own (TOML: note, overrides, "
        "[brains], [environments], or members)",
    )
    rp.add_argument(
        "--arms",
        help="capi-doya-2005: a comma-separated subset of the arms "
        "(changing-lrnn, fixed-ffnn, ...)",
    )
    rp.add_argument(
        "--compare",
        help="capi-doya-2005: another reproduction directory whose searches the report "
        "shows beside this one's (e.g. the paper variant beside --variant strong)",
    )
    _backend_args(rp)
    rp.add_argument("--quiet", action="store_true")

    var = sub.add_parser("variants", help="list a paper's variants: name, episodes a run, note")
    var.add_argument("paper", help="capi-doya-2005, zhang-arm or zhang-transport")

    b = sub.add_parser("bench", help="throughput of the kernels and of whole searches")
    b.add_argument("--json", action="store_true", help="print one JSON object")
    b.add_argument("--quick", action="store_true", help="smaller problem sizes")
    b.add_argument("--only", choices=tuple(BENCHES), default=None)
    return p


def _backend_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--backend", choices=("local", "ray"), default=None)
    p.add_argument("--address", default=None, help="ray: 'auto' or HOST:PORT")
    p.add_argument(
        "--workers",
        type=int,
        help="ray: number of workers; reproduce on the local backend: runs side by side "
        "(default: one per core; 1: one after another)",
    )

"""``python tests/fault_cli.py POINT -- ARGS...``: the ``evobrains`` command with a pause point,
for the fault-injection tests; also knows the toy paper (``tests/toy_paper.py``).

POINT is ``none``, or ``rename:PATTERN:N`` (pause at the N-th atomic rename onto a file whose
name matches PATTERN: the temp file is written, the rename not done), or ``append:N`` (pause
at the N-th metrics row, half of it written). At the pause it prints ``PAUSED`` on stdout and
sleeps; the test then kills it (SIGKILL), as a crash at that very point would.
"""

from __future__ import annotations

import fnmatch
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def _pause() -> None:
    print("PAUSED", flush=True)
    time.sleep(600)


def _install(point: str) -> None:
    from evobrains.runs import atomic, rundir

    kind, _, rest = point.partition(":")
    if kind == "rename":
        pattern, _, nth = rest.rpartition(":")
        seen = [0]

        class _Os:
            def __getattr__(self, name: str) -> object:
                return getattr(os, name)

            def replace(self, src: str, dst: str | os.PathLike) -> None:
                if fnmatch.fnmatch(Path(dst).name, pattern):
                    seen[0] += 1
                    if seen[0] == int(nth):
                        _pause()
                os.replace(src, dst)

        atomic.os = _Os()
    elif kind == "append":
        real, count = rundir.append_text, [0]

        def append(path: str | os.PathLike, text: str, **kw: object) -> None:
            count[0] += 1
            if count[0] == int(rest):
                real(path, text[: len(text) // 2])
                _pause()
            real(path, text, **kw)

        rundir.append_text = append
    elif kind != "none":
        raise SystemExit(f"fault_cli: unknown point {point!r}")


def main() -> int:
    point, sep, *args = sys.argv[1:]
    assert sep == "--", "usage: fault_cli.py POINT -- ARGS..."
    from evobrains.experiments import reproduce

    reproduce.REPRODUCERS["toy"] = "toy_paper"
    _install(point)
    from evobrains.cli import main as cli

    return cli(args)


if __name__ == "__main__":
    raise SystemExit(main())

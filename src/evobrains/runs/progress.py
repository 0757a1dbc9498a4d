"""Progress display: a tqdm bar with ETA on a terminal, plain lines otherwise, or nothing."""

from __future__ import annotations

import sys
import time
from typing import Any

__all__ = ["Progress"]


class Progress:
    """``mode``: 'auto' (bar on a terminal, lines otherwise), 'bar', 'lines' or 'quiet';
    ``unit``: what one step is (the bar's rate)."""

    def __init__(
        self,
        total: int,
        desc: str,
        *,
        mode: str = "auto",
        initial: int = 0,
        every_s: float = 5.0,
        unit: str = "gen",
    ) -> None:
        if mode == "auto":
            mode = "bar" if sys.stderr.isatty() else "lines"
        self.mode, self.total, self.desc, self.n = mode, total, desc, initial
        self.every_s, self._last = every_s, 0.0
        self._t0, self._n0 = time.perf_counter(), initial
        self._bar: Any = None
        if mode == "bar":
            from tqdm.auto import tqdm

            self._bar = tqdm(
                total=total, initial=initial, desc=desc, unit=unit, dynamic_ncols=True, leave=True
            )

    def update(self, n: int = 1, **info: object) -> None:
        self.n += n
        text = " ".join(
            f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in info.items()
        )
        if self._bar is not None:
            self._bar.set_postfix_str(text, refresh=False)
            self._bar.update(n)
        elif self.mode == "lines":
            now = time.perf_counter()
            if now - self._last >= self.every_s or self.n >= self.total:
                self._last = now
                done = self.n - self._n0
                rate = done / max(now - self._t0, 1e-9)
                eta = (self.total - self.n) / rate if rate > 0 else float("nan")
                print(
                    f"{self.desc}: {self.n}/{self.total} {text} eta={eta:.0f}s",
                    file=sys.stderr,
                    flush=True,
                )

    def write(self, text: str) -> None:
        if self.mode == "quiet":
            return
        if self._bar is not None:
            self._bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

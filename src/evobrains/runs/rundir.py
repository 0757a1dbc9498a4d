"""The run directory: everything a run writes, and everything a reader needs.

```
DIR/config.toml       the fully resolved config (re-runnable with `evobrains run DIR/config.toml`)
DIR/metrics.csv       generation,evaluations,best,mean,std,wall_s (an arm run: one row per
                      round, ACTIVE_METRICS_HEADER)
DIR/checkpoint/state.npz   the latest checkpoint (see checkpoint.py)
DIR/best.json         best genome, fitness, decoded structure (a search)
DIR/result.json, DIR/examples.csv   an arm run's result (see active_runner.py)
DIR/run.json          status, versions, seeds, times
DIR/figures/          PNG + SVG of the run report
DIR/report.html       the self-contained report
DIR/.lock             held by the one process that writes the directory (see lock.py)
```
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..params import ConfigError
from .atomic import append_text, atomic_write_json, atomic_write_text, fsync_file
from .lock import LOCK_NAME, vacant

__all__ = ["RunDir", "METRICS_HEADER", "ACTIVE_METRICS_HEADER"]

METRICS_HEADER = ("generation", "evaluations", "best", "mean", "std", "wall_s")
# An arm run's rows are rounds of active learning, not generations of a search: it has no
# fitness to give best/mean/std, so its metrics.csv has a header of its own.
ACTIVE_METRICS_HEADER = (
    "round",
    "examples",
    "queries",
    "epochs",
    "round_epochs",
    "accepted",
    "train_loss",
    "train_max_error",
    "bit_error_rate",
    "angle_error_deg",
    "hand_error_mm",
    "wall_s",
)
_HEADERS = (METRICS_HEADER, ACTIVE_METRICS_HEADER)
_INT_COLUMNS = {"generation", "evaluations", "round", "examples", "queries", "epochs",
                "round_epochs", "accepted"}  # fmt: skip


class RunDir:
    """``header``: the columns of metrics.csv (:data:`METRICS_HEADER` for a search,
    :data:`ACTIVE_METRICS_HEADER` for an arm run)."""

    def __init__(self, path: str | Path, header: tuple[str, ...] = METRICS_HEADER) -> None:
        self.path = Path(path)
        self.header = header

    # -- paths ---------------------------------------------------------------------------
    @property
    def config_path(self) -> Path:
        return self.path / "config.toml"

    @property
    def metrics_path(self) -> Path:
        return self.path / "metrics.csv"

    @property
    def checkpoint_path(self) -> Path:
        return self.path / "checkpoint" / "state.npz"

    @property
    def best_path(self) -> Path:
        return self.path / "best.json"

    @property
    def info_path(self) -> Path:
        return self.path / "run.json"

    @property
    def figures_dir(self) -> Path:
        return self.path / "figures"

    # -- creation ------------------------------------------------------------------------
    @classmethod
    def create(
        cls, path: str | Path, config_toml: str, header: tuple[str, ...] = METRICS_HEADER
    ) -> RunDir:
        """A new run directory; refuses a path that exists and is not an empty folder."""
        path = cls.check_new(path)
        path.mkdir(parents=True, exist_ok=True)
        rd = cls(path, header)
        # config.toml last: with it the folder is a run; without it, still a new one
        atomic_write_text(rd.metrics_path, ",".join(header) + "\n")
        atomic_write_text(rd.config_path, config_toml)
        return rd

    @staticmethod
    def is_new(path: str | Path) -> bool:
        """No run yet: no folder, an empty one, or one that a kill left while it was created
        (a released ``.lock``, temp files, a metrics.csv with only its header)."""
        path = Path(path)
        if vacant(path) or not path.is_dir() or (path / "config.toml").exists():
            return vacant(path)
        rest = [p for p in path.iterdir() if p.name != LOCK_NAME and not p.name.startswith(".tmp-")]
        headers = {",".join(h) for h in _HEADERS}
        return [p.name for p in rest] == ["metrics.csv"] and (
            rest[0].read_text(encoding="utf-8").strip() in headers
        )

    @staticmethod
    def check_new(path: str | Path) -> Path:
        """``path`` if it is new (:meth:`is_new`); else a ConfigError."""
        path = Path(path)
        if not RunDir.is_new(path):
            raise ConfigError(
                f"--out: got {str(path)!r}; allowed: a new or empty directory "
                "(use `evobrains resume` to continue a run)"
            )
        return path

    def is_run(self) -> bool:
        return self.config_path.is_file() and self.metrics_path.is_file()

    def require(self) -> RunDir:
        if not self.path.is_dir():
            raise ConfigError(f"run directory: got {str(self.path)!r}; it does not exist")
        if not self.is_run():
            raise ConfigError(
                f"run directory: got {str(self.path)!r}; allowed: a folder made by "
                "`evobrains run` (with config.toml and metrics.csv)"
            )
        return self

    # -- metrics -------------------------------------------------------------------------
    def append_metrics(self, row: dict[str, Any]) -> None:
        append_text(self.metrics_path, ",".join(_fmt(row[k]) for k in self.header) + "\n")

    def sync_metrics(self) -> None:
        """fsync metrics.csv: a checkpoint written after it never counts on rows that a power
        cut could still lose."""
        fsync_file(self.metrics_path)

    def truncate_metrics(self, last_generation: int) -> None:
        """Keep rows up to ``last_generation`` (an arm run: round; a resume recomputes the
        rest)."""
        text = self.metrics_path.read_text(encoding="utf-8")
        lines = text.splitlines()
        keep = [lines[0]]
        for line in lines[1:]:
            parts = line.split(",")
            try:
                g = int(parts[0])
            except ValueError:
                break  # a torn last line from a crash
            if len(parts) != len(self.header) or g > last_generation:
                break
            keep.append(line)
        atomic_write_text(self.metrics_path, "\n".join(keep) + "\n")

    def metrics(self) -> dict[str, np.ndarray]:
        """Columns of metrics.csv as float arrays (counters as ints)."""
        rows = list(csv.DictReader(io.StringIO(self.metrics_path.read_text(encoding="utf-8"))))
        out: dict[str, np.ndarray] = {}
        for k in self.header:
            vals = [r[k] for r in rows if r.get(k) not in (None, "")]
            dtype = np.int64 if k in _INT_COLUMNS else np.float64
            out[k] = np.array(vals, dtype=dtype)
        return out

    # -- best and info -------------------------------------------------------------------
    def write_best(self, best: dict[str, Any]) -> None:
        atomic_write_json(self.best_path, best)

    def best(self) -> dict[str, Any]:
        return json.loads(self.best_path.read_text(encoding="utf-8"))

    def write_info(self, info: dict[str, Any]) -> None:
        atomic_write_json(self.info_path, info)

    def info(self) -> dict[str, Any]:
        if not self.info_path.is_file():
            return {}
        return json.loads(self.info_path.read_text(encoding="utf-8"))

    def is_finished(self, result: str = "best.json") -> bool:
        """run.json says finished and the ``result`` file it announces is there (a search's
        best.json, an arm run's result.json; both are written before run.json). An unreadable
        run.json is not finished: resume decides from the checkpoint."""
        if not self.is_run() or not (self.path / result).is_file():
            return False
        try:
            info = self.info()
        except ValueError:
            return False
        return isinstance(info, dict) and info.get("status") == "finished"


def _fmt(v: Any) -> str:
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)

"""The report of one run directory: fitness curves, the task's own figures, the config.

A quality-diversity run's report also maps its archive (:mod:`.elite_map`).

``evobrains run`` (at the end of a run) and ``evobrains report DIR`` call
:func:`build_run_report`; it reads only the run directory, so it rebuilds a report without
re-running anything. It holds the run directory's lock while it writes (figures/ and
report.html), so a report of a run that another process is still writing fails at once with
one line naming that process (:class:`~evobrains.runs.lock.DirectoryLocked`); a finished run
has no writer and is never blocked. ``RUN_FIGURES`` maps a task to the figures of its world
for the best individual (``(problem=, config=, genome=) -> [(name, figure, caption), ...]``).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..config import ArmConfig
from ..runs import RunDir, load_run_config
from ..runs.atomic import WriteFailed
from ..runs.lock import DirectoryLock
from ..tasks import build_problem
from . import arm, foraging, transport
from .elite_map import archive_figure
from .figures import plt, save_figure
from .html import write_html_report

__all__ = ["build_run_report", "RUN_FIGURES"]

RUN_FIGURES: dict[str, Callable[..., list]] = {
    "foraging": foraging.run_figures,
    "transport": transport.run_figures,
}


def build_run_report(run_dir: str | Path) -> Path:
    """Figures and ``report.html`` of one run directory; returns the page's path."""
    rd = RunDir(run_dir).require()
    with DirectoryLock(rd.path, what="run directory"):
        try:
            return _build(rd)
        except WriteFailed as e:
            e.then = e.then or f"free space or make it writable, then `evobrains report {rd.path}`"
            raise


def _build(rd: RunDir) -> Path:
    config = load_run_config(rd)
    if isinstance(config, ArmConfig):  # active learning: rounds and errors, no fitness
        return _write(rd, arm.run_blocks(rd.path, config))
    m = rd.metrics()
    blocks: list[tuple] = [("text", config.run.description or config.run.task)]
    if m["generation"].size:
        fig, ax = plt.subplots(figsize=(6.4, 3.6))
        ax.plot(m["generation"], m["best"], label="best")
        ax.plot(m["generation"], m["mean"], label="population mean")
        ax.fill_between(
            m["generation"],
            m["mean"] - m["std"],
            m["mean"] + m["std"],
            alpha=0.2,
            linewidth=0,
            label="mean ± sd",
        )
        ax.set_xlabel("generation")
        ax.set_ylabel("fitness")
        ax.legend()
        ax.grid(alpha=0.3)
        paths = save_figure(fig, rd.figures_dir, "fitness")
        blocks += [
            ("heading", "Fitness"),
            ("figure", paths["png"], "Best and mean fitness per generation."),
        ]
    problem = build_problem(config.problem_spec())
    archive = archive_figure(rd, config, problem)
    if archive is not None and archive[0] is None:
        blocks += [("heading", "Archive"), ("text", archive[1])]
    elif archive is not None:
        paths = save_figure(archive[0], rd.figures_dir, "archive")
        blocks += [("heading", "Archive"), ("figure", paths["png"], archive[1])]
    best = rd.best() if rd.best_path.is_file() else None
    if best is not None:
        blocks += [
            ("heading", "Best individual"),
            (
                "table",
                [
                    {
                        "fitness": best["fitness"],
                        "generation": best["generation"],
                        "evaluations": best["evaluations"],
                    }
                ],
            ),
        ]
        figures = RUN_FIGURES.get(config.run.task)
        if figures is not None:
            genome = np.array(best["genome"], dtype=np.float64)
            for name, fig, caption in figures(problem=problem, config=config, genome=genome):
                paths = save_figure(fig, rd.figures_dir, name)
                blocks.append(("figure", paths["png"], caption))
    return _write(rd, blocks)


def _write(rd: RunDir, blocks: list[tuple]) -> Path:
    blocks = [*blocks, ("heading", "Configuration"), ("config", rd.config_path.read_text())]
    info = rd.info()
    meta = {k: info[k] for k in ("status", "seed", "wall_s") if k in info}
    return write_html_report(
        rd.path / "report.html", f"evobrains run: {rd.path.name}", blocks, meta=meta
    )

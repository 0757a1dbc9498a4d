"""Saving figures (PNG for the report, SVG for papers) and the shared fitness-curve plot."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # reports are made headless; no display is ever needed

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["save_figure", "save_figures", "plot_fitness_curves", "plt"]


def save_figure(fig: Any, out_dir: str | Path, name: str, *, dpi: int = 110) -> dict[str, Path]:
    """Write ``name.png`` and ``name.svg`` into ``out_dir`` and close the figure.

    The layout and the tight bounding box are computed once and shared by both formats:
    ``bbox_inches="tight"`` would lay the figure out and draw it twice per format, and those
    four layouts were most of a report's time (about 15 of 20 s for the Capi & Doya page)."""
    import io

    from ..runs.atomic import atomic_write_bytes

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fig.set_dpi(dpi)  # lay out at the PNG's resolution, as savefig itself would
    fig.draw_without_rendering()  # runs the layout engine (constrained, tight) once
    fig.set_layout_engine("none")  # keep those positions for both formats
    bbox = fig.get_tightbbox(fig.canvas.get_renderer())
    bbox = bbox.padded(matplotlib.rcParams["savefig.pad_inches"])
    paths = {}
    for ext in ("png", "svg"):
        buf = io.BytesIO()
        fig.savefig(
            buf,
            format=ext,
            dpi=dpi,
            bbox_inches=bbox,
            metadata={"Date": None} if ext == "svg" else None,
        )
        paths[ext] = atomic_write_bytes(out_dir / f"{name}.{ext}", buf.getvalue())
    plt.close(fig)
    return paths


# what a forked figure worker draws: set before the fork, so the children inherit it
_PENDING: list[tuple[str, Callable[[], Any]]] = []


def _draw(name: str, make: Callable[[], Any], out_dir: str | Path) -> tuple[Any, Any]:
    fig, extra = make()
    return (None if fig is None else save_figure(fig, out_dir, name)), extra


def _draw_pending(i: int, out_dir: str) -> tuple[Any, Any]:
    return _draw(*_PENDING[i], out_dir)


def save_figures(
    specs: Sequence[tuple[str, Callable[[], Any]]], out_dir: str | Path, *, workers: int = 0
) -> list[tuple[Any, Any]]:
    """Draw and save several figures: ``make()`` returns ``(figure, extra)``; the result is
    ``(save_figure's paths, extra)`` per spec, in order (paths ``None`` where ``make``
    returned no figure, having written its own file: an animation).

    Drawing is matplotlib's, one core per figure, so with more than one core the figures are
    drawn in forked worker processes (``workers``: 0 = one per core), which inherit the data
    the ``make`` closures read instead of pickling it. Each figure is the same whichever
    process draws it. Serial where fork is not available (Windows, macOS' default)."""
    import multiprocessing
    import sys

    if workers <= 0:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
    workers = min(workers, len(specs))
    forkable = "fork" in multiprocessing.get_all_start_methods() and sys.platform != "darwin"
    if workers <= 1 or not forkable:
        return [_draw(name, make, out_dir) for name, make in specs]
    from concurrent.futures import ProcessPoolExecutor

    _PENDING[:] = list(specs)
    try:
        # fork, unlike the run pool's spawn (runs/jobs.py): the children only draw, and never
        # enter a compiled kernel, whose threads a fork does not carry
        ctx = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
            jobs = [pool.submit(_draw_pending, i, str(out_dir)) for i in range(len(specs))]
            return [job.result() for job in jobs]
    finally:
        _PENDING.clear()


def plot_fitness_curves(
    ax: Any,
    generations: np.ndarray,
    curves: np.ndarray,
    *,
    label: str,
    color: str | None = None,
    band: bool = True,
    linestyle: str = "-",
) -> None:
    """Mean over seeds (rows of ``curves``) with a 95 % t-interval band."""
    curves = np.atleast_2d(np.asarray(curves, dtype=np.float64))
    mean = curves.mean(axis=0)
    line = ax.plot(generations, mean, label=label, color=color, linestyle=linestyle)[0]
    if band and curves.shape[0] > 1:
        from scipy import stats

        sem = curves.std(axis=0, ddof=1) / np.sqrt(curves.shape[0])
        half = stats.t.ppf(0.975, curves.shape[0] - 1) * sem
        ax.fill_between(
            generations, mean - half, mean + half, color=line.get_color(), alpha=0.2, linewidth=0
        )

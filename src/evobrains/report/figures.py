"""Saving figures (PNG for the report, SVG for papers) and the shared fitness-curve plot."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # reports are made headless; no display is ever needed

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["save_figure", "plot_fitness_curves", "plt"]


def save_figure(fig: Any, out_dir: str | Path, name: str, *, dpi: int = 110) -> dict[str, Path]:
    """Write ``name.png`` and ``name.svg`` into ``out_dir`` and close the figure."""
    import io

    from ..runs.atomic import atomic_write_bytes

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {}
    for ext in ("png", "svg"):
        buf = io.BytesIO()
        fig.savefig(
            buf,
            format=ext,
            dpi=dpi,
            bbox_inches="tight",
            metadata={"Date": None} if ext == "svg" else None,
        )
        paths[ext] = atomic_write_bytes(out_dir / f"{name}.{ext}", buf.getvalue())
    plt.close(fig)
    return paths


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

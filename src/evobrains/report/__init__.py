"""Reports: figures (PNG + SVG), self-contained HTML, animations, and each world's drawing.

``figures`` (``save_figure``, ``save_figures`` in parallel, fitness curves), ``html`` (the
self-contained page), ``run_report`` (one run directory's report), and the worlds' figures:
``foraging`` (paths, activations, Hinton diagrams, animation), ``transport`` (paths, SOM
settling, animation), ``arm`` (workspace explored, joint-angle space).
"""

from .figures import plot_fitness_curves, save_figure, save_figures
from .html import write_html_report
from .run_report import build_run_report

__all__ = [
    "plot_fitness_curves",
    "save_figure",
    "save_figures",
    "write_html_report",
    "build_run_report",
]

"""Reports: figures (PNG + SVG), self-contained HTML, animations."""

from .figures import plot_fitness_curves, save_figure
from .html import write_html_report

__all__ = ["plot_fitness_curves", "save_figure", "write_html_report"]

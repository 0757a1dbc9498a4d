"""Capi & Doya (2005): evolution of neural architecture fitting environmental dynamics.

``driver`` (the arms, the variants, evolve and build the report), ``variant_files`` (the
search variants as files, ``variants/*.toml``), ``claims`` (re-measured controllers and the
six claims), ``figures`` (Figs. 4-10, the animation, the report page), ``explain`` (what may
explain a failing claim).
"""

from .driver import (
    ALIASES,
    ARMS,
    DEFAULT_SEEDS,
    QUICK_SEEDS,
    VARIANTS,
    build_report,
    planned_runs,
    read_variant_file,
    reproduce,
    variant_names,
    variant_table,
)

__all__ = [
    "ALIASES",
    "ARMS",
    "DEFAULT_SEEDS",
    "QUICK_SEEDS",
    "VARIANTS",
    "reproduce",
    "build_report",
    "planned_runs",
    "read_variant_file",
    "variant_names",
    "variant_table",
]

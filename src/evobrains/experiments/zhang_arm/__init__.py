"""Zhang et al., sec. 2: the robot arm that generates its own training examples.

``driver`` (run every method and seed, save the runs, build the report), ``claims`` (the
measured claims), ``figures`` (learning curves, Fig. 5, configuration space, the locality-
efficiency trade-off, the report page). Variants: ``fair`` (default) and ``as-read``.
"""

from .driver import (
    DEFAULT_SEEDS,
    DEFAULT_VARIANT,
    QUICK_SEEDS,
    VARIANTS,
    build_report,
    methods,
    reproduce,
    settings,
)

__all__ = [
    "reproduce",
    "build_report",
    "settings",
    "methods",
    "VARIANTS",
    "DEFAULT_VARIANT",
    "DEFAULT_SEEDS",
    "QUICK_SEEDS",
]

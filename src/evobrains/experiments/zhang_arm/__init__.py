"""Zhang et al., sec. 2: the robot arm that generates its own training examples.

``driver`` (run every method and seed, save the runs, build the report), ``claims`` (the
measured claims), ``figures`` (learning curves, Fig. 5, configuration space, the report page).
"""

from .driver import DEFAULT_SEEDS, QUICK_SEEDS, build_report, reproduce, settings

__all__ = ["reproduce", "build_report", "settings", "DEFAULT_SEEDS", "QUICK_SEEDS"]

"""Zhang et al., sec. 3-4: collective table transport by a team of multinet robots.

``driver`` (evolve one team per seed, build the report), ``claims`` (the measurements and
the four claims), ``figures`` (Figs. 8-10, herding, Lyapunov exponents, animation, the
report page),
``explain`` (what may explain a failing claim).
"""

from .driver import DEFAULT_SEEDS, QUICK_SEEDS, VARIANTS, build_report, reproduce

__all__ = ["reproduce", "build_report", "DEFAULT_SEEDS", "QUICK_SEEDS", "VARIANTS"]

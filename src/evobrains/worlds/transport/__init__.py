"""Collective table transport (Zhang et al., sec. 3-4): a team of multinet robots.

The public API; the modules: ``problem`` (:class:`TransportParams`, :class:`TransportProblem`,
whose docstring is the spec sheet), ``physics`` (:class:`TransportConsts`, the layout,
detectors, moves and penalties, and ``team_reset`` / ``team_sense`` / ``team_step``: the
world stepped from outside), ``brain_rollout`` (the multinet team's compiled rollout,
``evaluate_kernel``) and ``reference`` (the pure-Python twin, for tests).
"""

from .physics import STAT_NAMES, TransportConsts
from .problem import MAX_FITNESS, TransportParams, TransportProblem

__all__ = ["TransportParams", "TransportProblem", "STAT_NAMES", "TransportConsts", "MAX_FITNESS"]

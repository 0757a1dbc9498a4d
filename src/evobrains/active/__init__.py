"""Active example generation and selection (Zhang et al., sec. 2) and passive baselines.

The pieces work alone: :func:`generate_candidates` breeds new inputs from labelled ones with a
GA, :func:`select_critical` keeps those any ``predict``-able model gets most wrong, and
:func:`run_method` runs the whole loop of Fig. 4 (or a baseline) for the robot arm, in one call;
:class:`ActiveLoop` runs it a round at a time, with a state to checkpoint and resume.
"""

from .generate import (
    evolve_candidates,
    generate_candidates,
    one_point_crossover,
    redraw_mutation,
    step_mutation,
    uniform_crossover,
)
from .loop import ActiveLoop, ActiveResult, generalisation, run_method
from .options import CRITICAL, METHODS, VARIANTS, ActiveParams
from .select import example_errors, novelty, select_critical, select_random, uncertainty

__all__ = [
    "generate_candidates",
    "evolve_candidates",
    "one_point_crossover",
    "uniform_crossover",
    "step_mutation",
    "redraw_mutation",
    "example_errors",
    "select_critical",
    "select_random",
    "uncertainty",
    "novelty",
    "METHODS",
    "VARIANTS",
    "CRITICAL",
    "ActiveParams",
    "ActiveResult",
    "generalisation",
    "run_method",
    "ActiveLoop",
]

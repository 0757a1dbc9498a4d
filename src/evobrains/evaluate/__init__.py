"""Evaluators: turn genomes and episode seeds into fitness, locally or on Ray.

``BACKENDS`` maps an ``[evaluation] backend`` name to a factory
``(spec, evaluation, problem) -> Evaluator``; :func:`make_evaluator` picks one. The Ray
backend's module is imported only when it is asked for (the ``ray`` extra is optional).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..tasks.problem import Problem, ProblemSpec
from .base import Evaluator
from .local import LocalEvaluator

__all__ = [
    "BACKENDS",
    "Evaluator",
    "LocalEvaluator",
    "Problem",
    "ProblemSpec",
    "make_evaluator",
]


def _local(spec: ProblemSpec, evaluation: Any, problem: Problem) -> Evaluator:
    return LocalEvaluator(problem, threads=getattr(evaluation, "threads", 0))


def _ray(spec: ProblemSpec, evaluation: Any, problem: Problem) -> Evaluator:
    from .ray_backend import RayEvaluator  # optional extra

    return RayEvaluator(spec, evaluation, problem)


BACKENDS: dict[str, Callable[[ProblemSpec, Any, Problem], Evaluator]] = {
    "local": _local,
    "ray": _ray,
}


def make_evaluator(spec: ProblemSpec, evaluation: Any, problem: Problem) -> Evaluator:
    """The evaluator the ``[evaluation]`` table asks for (``backend``, default local)."""
    return BACKENDS[getattr(evaluation, "backend", "local")](spec, evaluation, problem)

"""Evaluators: turn genomes and episode seeds into fitness, locally or on Ray."""

from .local import LocalEvaluator, make_evaluator
from .problem import Problem, ProblemSpec

__all__ = ["LocalEvaluator", "Problem", "ProblemSpec", "make_evaluator"]

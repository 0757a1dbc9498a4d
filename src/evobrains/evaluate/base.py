"""The evaluator interface that every backend implements."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..tasks.problem import Problem

__all__ = ["Evaluator", "evaluate_columns", "split_columns", "descriptor_count"]


class Evaluator:
    """``evaluator(genomes, seeds) -> (N, K) fitness``; same values on every backend. With
    ``descriptors=True`` (for quality-diversity algorithms) it returns ``(fitness (N, K),
    descriptors (N, D))`` from the problem's ``evaluate_descriptors``."""

    problem: Problem

    def __call__(self, genomes: np.ndarray, seeds: np.ndarray, *,
                 descriptors: bool = False) -> Any:  # fmt: skip
        raise NotImplementedError

    def close(self) -> None:
        return None


def evaluate_columns(problem: Problem, genomes: np.ndarray, seeds: np.ndarray,
                     descriptors: bool) -> np.ndarray:  # fmt: skip
    """(N, K) fitness, or (N, K + D) fitness then descriptors: one array, so any backend
    can ship a chunk's result as it ships fitness (:func:`split_columns` undoes it)."""
    if not descriptors:
        return np.asarray(problem.evaluate(genomes, seeds), dtype=np.float64)
    fit, desc = problem.evaluate_descriptors(genomes, seeds)
    return np.hstack([np.asarray(fit, dtype=np.float64), np.asarray(desc, dtype=np.float64)])


def split_columns(out: np.ndarray, episodes: int, descriptors: bool) -> Any:
    return (out[:, :episodes], out[:, episodes:]) if descriptors else out


def descriptor_count(problem: Problem) -> int:
    """How many behaviour descriptors the problem gives (0: none)."""
    return len(getattr(problem, "descriptor_names", ()))

"""The evaluator interface that every backend implements."""

from __future__ import annotations

import numpy as np

from ..tasks.problem import Problem

__all__ = ["Evaluator"]


class Evaluator:
    """``evaluator(genomes, seeds) -> (N, K) fitness``; same values on every backend."""

    problem: Problem

    def __call__(self, genomes: np.ndarray, seeds: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def close(self) -> None:
        return None

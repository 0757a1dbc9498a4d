"""The local backend: the problem's compiled kernel on this machine's threads."""

from __future__ import annotations

import numpy as np

from ..tasks.problem import Problem
from .base import Evaluator

__all__ = ["LocalEvaluator"]


class LocalEvaluator(Evaluator):
    def __init__(self, problem: Problem, *, threads: int = 0) -> None:
        self.problem = problem
        self.threads = threads

    def __call__(self, genomes: np.ndarray, seeds: np.ndarray) -> np.ndarray:
        if len(genomes) == 0:
            return np.zeros((0, np.shape(seeds)[1] if np.ndim(seeds) == 2 else 1))
        if self.threads:
            import numba

            previous = numba.get_num_threads()
            numba.set_num_threads(min(self.threads, numba.config.NUMBA_NUM_THREADS))
            try:
                return self.problem.evaluate(genomes, seeds)
            finally:
                numba.set_num_threads(previous)
        return self.problem.evaluate(genomes, seeds)

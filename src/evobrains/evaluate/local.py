"""The local backend: the problem's compiled kernel on this machine's threads."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..tasks.problem import Problem
from .base import Evaluator, descriptor_count, evaluate_columns, split_columns

__all__ = ["LocalEvaluator"]


class LocalEvaluator(Evaluator):
    def __init__(self, problem: Problem, *, threads: int = 0) -> None:
        self.problem = problem
        self.threads = threads

    def __call__(self, genomes: np.ndarray, seeds: np.ndarray, *,
                 descriptors: bool = False) -> Any:  # fmt: skip
        K = np.shape(seeds)[1] if np.ndim(seeds) == 2 else 1
        if len(genomes) == 0:
            return split_columns(np.zeros((0, K + descriptors * descriptor_count(self.problem))),
                                 K, descriptors)  # fmt: skip
        if self.threads:
            import numba

            previous = numba.get_num_threads()
            numba.set_num_threads(min(self.threads, numba.config.NUMBA_NUM_THREADS))
            try:
                out = evaluate_columns(self.problem, genomes, seeds, descriptors)
            finally:
                numba.set_num_threads(previous)
        else:
            out = evaluate_columns(self.problem, genomes, seeds, descriptors)
        return split_columns(out, K, descriptors)

"""What an evaluator evaluates: a Problem (a world with a brain, or a test function).

A problem is built from plain data (its task name, its validated config sections and the run
seed), so a worker process or a Ray node can rebuild the same problem from the same data.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..genome import GenomeLayout

__all__ = ["Problem", "ProblemSpec"]


@runtime_checkable
class Problem(Protocol):
    """A batch fitness function over genomes.

    ``evaluate(genomes, seeds)`` takes ``(N, G)`` float64 genomes and ``(N, K)`` uint64
    episode seeds (one per individual and episode, :func:`evobrains.seeding.episode_seeds`)
    and returns ``(N, K)`` float64 per-episode fitness, to be maximised. It must give the
    same value for a row whatever the other rows of the batch, the thread count or the
    process it runs in.
    """

    layout: GenomeLayout

    def evaluate(self, genomes: np.ndarray, seeds: np.ndarray) -> np.ndarray: ...

    def describe(self, genome: np.ndarray) -> dict[str, Any]: ...


@dataclass(frozen=True)
class ProblemSpec:
    """Plain data that rebuilds a problem anywhere: :func:`evobrains.tasks.build_problem`."""

    task: str
    sections: dict[str, dict[str, Any]]
    seed: int
    training: bool = False  # the search's own episodes: the task's training tables apply
    # with training: the generation the episodes are for (a task's training tables may start
    # later, Task.training_from); None: the run's last
    generation: int | None = None

"""A run's episodes over its generations: the problem and evaluator of the search's own
episodes, rebuilt when a task's training tables start late (incremental evolution)."""

from __future__ import annotations

from typing import Any

from ..config import Config
from ..evaluate import make_evaluator
from ..tasks import TASKS, Problem, build_problem

__all__ = ["Stage"]


class Stage:
    """The problem and evaluator of a search's own episodes. A task's training tables may
    start late (``Task.training_from``, incremental evolution): until then they are the test
    world's; at that generation both are rebuilt and the algorithm told that its scores are
    of the old world (``world_changed``). ``told``: the last generation the algorithm was
    told (-1: none); whether the world has changed follows from it, so a resumed run picks
    up where it was, and one killed while re-scoring re-scores again."""

    def __init__(self, config: Config, told: int, problem: Problem) -> None:
        self.config = config
        self.start = TASKS[config.run.task].training_from(config.sections)
        self.late = self.start == 0 or told >= self.start
        self.problem = problem if self.late else None
        self._build()

    def _build(self) -> None:
        spec = self.config.problem_spec(
            training=True, generation=None if self.late else self.start - 1
        )
        if self.problem is None:
            self.problem = build_problem(spec)
        self.evaluator = make_evaluator(spec, self.config.evaluation, self.problem)

    def advance(self, algo: Any, generation: int) -> None:
        """Before ``generation`` is asked: change the episodes if it is their first."""
        if self.late or generation < self.start:
            return
        self.evaluator.close()
        self.late, self.problem = True, None
        self._build()
        if algo.started:
            algo.world_changed()

    def close(self) -> None:
        self.evaluator.close()

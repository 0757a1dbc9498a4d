"""The task registry: what a config's ``task`` can name, and how its Problem is built.

A task (:class:`Task`) says which config tables it reads (name -> params class), how to build
its :class:`Problem` from those params and the run seed, and any cross-section check.
``TASKS`` lists every task, one module each; the CLI, the runner, the backends (local and
Ray workers), the outside-optimizer API and the docs generator all reach problems through
it, never through a paper's module. Adding a task is a module here and a line in ``TASKS``.

The arm of Zhang et al. (sec. 2) has no task: its learner is not a genome evaluated on
episodes but an MLP trained on examples that :mod:`evobrains.active` generates.
"""

from __future__ import annotations

from . import foraging, functions, transport
from .base import Task
from .problem import Problem, ProblemSpec

__all__ = ["Task", "TASKS", "Problem", "ProblemSpec", "build_problem"]

TASKS: dict[str, Task] = {
    "function": functions.TASK,
    "foraging": foraging.TASK,
    "transport": transport.TASK,
}


def build_problem(spec: ProblemSpec) -> Problem:
    """Rebuild a problem from plain data (used locally and on Ray workers alike)."""
    task = TASKS[spec.task]
    sections = {
        k: cls.from_dict(spec.sections.get(k), prefix=f"{k}.") for k, cls in task.sections.items()
    }
    if not _training_applies(task, spec, sections):  # training-only tables at their defaults
        sections.update({k: task.sections[k]() for k in task.training_sections})
    return task.build(sections, spec.seed)


def _training_applies(task: Task, spec: ProblemSpec, sections: dict) -> bool:
    """A training spec gets the training tables from ``task.training_from`` on (the test
    world's episodes before it)."""
    if not spec.training:
        return False
    return spec.generation is None or spec.generation >= task.training_from(sections)

"""The task registry: what a config's ``task`` can name.

A task says which config tables it reads (name -> params class), how to build its
:class:`~evobrains.evaluate.problem.Problem` from those params and the run seed, any
cross-section check, and which figures a run report adds. Registering a task is all it takes
for the CLI, the runner, the backends and the common tests to know it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..evaluate.problem import Problem, ProblemSpec
from ..params import Params

__all__ = ["Task", "TASKS", "register", "build_problem"]


def _no_check(config: Any) -> None:
    return None


@dataclass(frozen=True)
class Task:
    name: str
    summary: str
    sections: dict[str, type[Params]]
    build: Callable[[dict[str, Params], int], Problem]
    check: Callable[[Any], None] = _no_check
    # (run_dir, problem, config, best_genome) -> list of (title, matplotlib Figure)
    figures: Callable[..., list] | None = None
    extra: dict[str, Any] = field(default_factory=dict)


TASKS: dict[str, Task] = {}


def register(task: Task) -> Task:
    TASKS[task.name] = task
    return task


def build_problem(spec: ProblemSpec) -> Problem:
    """Rebuild a problem from plain data (used locally and on Ray workers alike)."""
    task = TASKS[spec.task]
    sections = {
        k: cls.from_dict(spec.sections.get(k), prefix=f"{k}.") for k, cls in task.sections.items()
    }
    return task.build(sections, spec.seed)


# -- the built-in tasks ----------------------------------------------------------------------
def _register_builtin() -> None:
    from ..worlds.functions import FunctionParams, FunctionProblem

    register(
        Task(
            name="function",
            summary="test functions (GAOT demo, Rastrigin, sphere)",
            sections={"function": FunctionParams},
            build=lambda s, seed: FunctionProblem(s["function"]),
        )
    )
    # Worlds register themselves from their experiment modules.
    import importlib

    for mod in ("foraging", "transport"):
        try:
            importlib.import_module(f"evobrains.experiments.{mod}_task")
        except ModuleNotFoundError as e:  # a world not built yet
            if e.name != f"evobrains.experiments.{mod}_task":
                raise


_register_builtin()

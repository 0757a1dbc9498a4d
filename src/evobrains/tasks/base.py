"""What a task is: the config tables it reads and how it builds its Problem from them."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..params import Params
from .problem import Problem

__all__ = ["Task"]


def _no_check(config: Any) -> None:
    return None


def _from_start(sections: dict[str, Params]) -> int:
    return 0


@dataclass(frozen=True)
class Task:
    """A task of the registry (:data:`evobrains.tasks.TASKS`).

    ``sections``: config table name -> params class; ``build(sections, seed) -> Problem``
    from the validated tables and the run seed; ``check(config)``: cross-section rules,
    run before anything is compiled or written (a ConfigError).
    """

    name: str
    summary: str
    sections: dict[str, type[Params]]
    build: Callable[[dict[str, Params], int], Problem]
    check: Callable[[Any], None] = _no_check
    # tables that shape a search's training episodes only: a spec that is not a training
    # one (tests, claims, reports) builds its problem with their defaults
    training_sections: tuple[str, ...] = ()
    # training_from(sections): the generation from which a search's episodes are the training
    # tables' (incremental evolution: before it they are the test world's); 0 from the start
    training_from: Callable[[dict[str, Params]], int] = _from_start

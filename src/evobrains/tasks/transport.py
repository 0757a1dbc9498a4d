"""The ``transport`` task: Zhang et al.'s collective table transport (sec. 3-4).

Config tables: ``[world]`` (:class:`~evobrains.worlds.transport.TransportParams`) and
``[brain]`` (:class:`~evobrains.brains.multinet.MultinetParams`).
"""

from __future__ import annotations

from typing import Any

from ..brains.multinet import MultinetParams
from ..worlds.transport import TransportParams, TransportProblem
from .base import Task

__all__ = ["build", "TASK"]


def build(sections: dict[str, Any], seed: int) -> TransportProblem:
    return TransportProblem(sections["world"], sections["brain"])


TASK = Task(
    name="transport",
    summary="collective table transport by a cloned team of chaotic multinet robots (Zhang et al.)",
    sections={"world": TransportParams, "brain": MultinetParams},
    build=build,
)

"""The ``foraging`` task: Capi & Doya (2005)'s food-nest-water-nest foraging.

Config tables: ``[world]`` (:class:`~evobrains.worlds.foraging.ForagingParams`) and
``[brain]`` (:class:`~evobrains.brains.BrainParams`: ``name = "ffnn" | "grnn" | "lrnn"``,
``"elman"`` accepted for ``"grnn"``) and ``[behaviour]``
(:class:`~evobrains.worlds.foraging.BehaviourParams`: the descriptors a quality-diversity
search maps). The fixed landmark layout comes from the run seed
(``seeding.world_seed``), so every worker that rebuilds the problem from the same config sees
the same arena.
"""

from __future__ import annotations

from typing import Any

from ..brains import BrainParams
from ..worlds.foraging import BehaviourParams, ForagingParams, ForagingProblem
from .base import Task

__all__ = ["build", "check", "TASK"]


def build(sections: dict[str, Any], seed: int) -> ForagingProblem:
    return ForagingProblem(
        sections["world"], sections["brain"], seed, descriptors=sections["behaviour"].descriptors
    )


def check(config: Any) -> None:
    """Cross-section rules before anything is compiled or run: building the problem places
    the landmarks (a ConfigError when the placement rule cannot be met) and the layout."""
    build(config.sections, config.run.seed)


TASK = Task(
    name="foraging",
    summary="Capi & Doya 2005: Cyber Rodent food-nest-water-nest foraging (ffnn, grnn, lrnn)",
    sections={"world": ForagingParams, "brain": BrainParams, "behaviour": BehaviourParams},
    build=build,
    check=check,
)

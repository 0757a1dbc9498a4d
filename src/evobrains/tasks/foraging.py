"""The ``foraging`` task: Capi & Doya (2005)'s food-nest-water-nest foraging.

Config tables: ``[world]`` (:class:`~evobrains.worlds.foraging.ForagingParams`) and
``[brain]`` (:class:`~evobrains.brains.BrainParams`: ``name = "ffnn" | "grnn" | "lrnn"``,
``"elman"`` accepted for ``"grnn"``), ``[behaviour]``
(:class:`~evobrains.worlds.foraging.BehaviourParams`: the descriptors a quality-diversity
search maps) and ``[training]`` (:class:`~evobrains.worlds.foraging.TrainingParams`: how a
search's training episodes differ from the test world; read only when the spec is a
training one, ``ProblemSpec.training``). The fixed landmark layout comes from the run seed
(``seeding.world_seed``), so every worker that rebuilds the problem from the same config sees
the same arena.
"""

from __future__ import annotations

from typing import Any

from ..brains import BrainParams
from ..params import ConfigError
from ..worlds.foraging import BehaviourParams, ForagingParams, ForagingProblem, TrainingParams
from .base import Task

__all__ = ["build", "check", "TASK"]


def build(sections: dict[str, Any], seed: int) -> ForagingProblem:
    return ForagingProblem(
        sections["world"],
        sections["brain"],
        seed,
        descriptors=sections["behaviour"].descriptors,
        training_swaps=sections["training"].swaps,
        training_exchange=sections["training"].exchange,
        training_swap_share=sections["training"].swap_share,
    )


def check(config: Any) -> None:
    """Cross-section rules before anything is compiled or run: building the problem places
    the landmarks (a ConfigError when the placement rule cannot be met) and the layout."""
    swaps = config.sections["training"].swaps
    if swaps and config.sections["world"].environment != "changing":
        raise ConfigError(
            f"training.swaps: got {swaps}; allowed: 0 unless world.environment = 'changing'"
        )
    share = config.sections["training"].swap_share
    if share < 1 and not swaps:
        raise ConfigError(
            f"training.swap_share: got {share}; allowed: 1 unless training.swaps > 0 (it is "
            "the share of episodes that have those swaps)"
        )
    start = config.sections["training"].from_generation
    if start and not (swaps or config.sections["training"].exchange):
        raise ConfigError(
            f"training.from_generation: got {start}; allowed: 0 unless training.swaps > 0 "
            "or training.exchange > 0 (before it the episodes are the test world's, so "
            "without either nothing changes)"
        )
    if start > config.run.generations:
        raise ConfigError(
            f"training.from_generation: got {start}; allowed: 0 to the run's generations "
            f"({config.run.generations})"
        )
    build(config.sections, config.run.seed)


def training_from(sections: dict[str, Any]) -> int:
    return sections["training"].from_generation


TASK = Task(
    name="foraging",
    summary="Capi & Doya 2005: Cyber Rodent food-nest-water-nest foraging (ffnn, grnn, lrnn)",
    sections={
        "world": ForagingParams,
        "brain": BrainParams,
        "behaviour": BehaviourParams,
        "training": TrainingParams,
    },
    training_sections=("training",),
    training_from=training_from,
    build=build,
    check=check,
)

"""The Cyber Rodent food-nest-water-nest foraging world (Capi & Doya 2005, sec. 2-3, 5).

The public API; the modules: ``problem`` (:class:`ForagingParams`, :class:`BehaviourParams`,
:class:`ForagingProblem`, whose docstring is the spec sheet, ``make_world``), ``physics``
(:class:`WorldConsts`, the landmark ids, the per-agent physics both compiled drivers inline),
``brain_rollout`` (the compiled brain rollout, the visit and memory counts), ``stepping``
(``world_reset`` / ``world_step``: the world stepped from outside), ``stats`` (statistics of
traces and of the rollout's counts), ``training`` (:class:`TrainingParams`, the
``[training]`` table) and ``reference`` (the pure-Python twin, for tests).
"""

from .brain_rollout import N_VISIT_STATS, POLICIES
from .physics import FOOD, NEST, WATER, WorldConsts
from .problem import (
    COLOURS,
    DESCRIPTORS,
    LANDMARKS,
    MAX_STEPS,
    MAX_SUBSTEPS,
    BehaviourParams,
    ForagingParams,
    ForagingProblem,
    make_world,
    place_landmarks,
)
from .stats import (
    descriptor,
    episode_stats,
    layout_phases,
    memory_information,
    nest_alternation,
    swap_first_visit,
)
from .training import (
    TrainingParams,
    exchange_food_water,
    exchanged_episodes,
    swap_world_episodes,
)

__all__ = [
    # the world and its tables (problem, training)
    "ForagingParams",
    "BehaviourParams",
    "TrainingParams",
    "ForagingProblem",
    "DESCRIPTORS",
    "make_world",
    "place_landmarks",
    "LANDMARKS",
    "COLOURS",
    "MAX_STEPS",
    "MAX_SUBSTEPS",
    "exchange_food_water",
    "exchanged_episodes",
    "swap_world_episodes",
    # the compiled world's constants and ids (physics, brain_rollout)
    "WorldConsts",
    "FOOD",
    "WATER",
    "NEST",
    "N_VISIT_STATS",
    "POLICIES",
    # statistics of episodes and of the rollout's counts (stats)
    "descriptor",
    "episode_stats",
    "nest_alternation",
    "memory_information",
    "swap_first_visit",
    "layout_phases",
]

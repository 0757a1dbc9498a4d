"""How a search's training episodes differ from the foraging test world (beyond the paper).

The ``[training]`` table (:class:`TrainingParams`) and the rules it needs outside the
compiled kernel: which training episodes are *exchanged*, food and water in each other's
place for the whole episode (:func:`exchanged_episodes`), and, with ``swap_share`` < 1,
which have the training world's ``swaps`` changes of layout, the rest the test world's two
(:func:`swap_world_episodes`). An exchanged episode is an ordinary rollout of the run's
layout with the two landmarks' positions exchanged in every layout phase, a swap-world one
an ordinary rollout with the training world's constants, so the kernel and its reference
twin are untouched.

Why exchange: the searched controllers that miss the strong search's bar pick the food or the
water by where it lies, not by its colour (docs/capi-doya-2005.md, ``swap_first_visit``), a
strategy that is right in the run's layout and wrong after each swap. In an exchanged episode
it is wrong from the start, so a share of such episodes in every generation presses on it
without changing the world all at once, as a late change of world does (``from_generation``).
``swap_share`` does the same for the swaps: a share of every generation's episodes has more
of them, so no archive meets the harder world all at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ...kernels.rng import splitmix64, to_unit
from ...params import Interval, Params, param
from .physics import FOOD, NEST, WATER

__all__ = ["TrainingParams", "exchanged_episodes", "swap_world_episodes", "exchange_food_water"]

# xor-ed into an episode seed before hashing, so that the choice is not the first word of
# the episode's own noise stream (which starts from splitmix64 of the bare seed)
_EXCHANGE_TAG = np.uint64(0x65786368616E6765)  # "exchange"
# another tag for the swap world, so that the two choices are independent of each other
_SWAP_TAG = np.uint64(0x7377617073686172)  # "swapshar"


@dataclass(frozen=True)
class TrainingParams(Params):
    """The ``[training]`` table (beyond the paper): how training episodes differ from the
    test world. Only a search's own evaluations read it (``ProblemSpec.training``); the
    selection of the reported genome uses it too, the test episodes, claims and reports
    never do."""

    swaps: int = param(
        0,
        Interval(int, 0, 1000),
        "changing environment: food and water swap this many times in a training episode, "
        "evenly spaced (0: as the test world, at T/3 and back at 2T/3); a controller that "
        "follows the layout instead of the sequence errs once a swap",
    )
    exchange: float = param(
        0.0,
        Interval(float, 0, 1),
        "share of training episodes in which food and water exchange places for the whole "
        "episode (in every layout phase), chosen by a hash of the episode seed; a controller "
        "that picks food or water by where it lies errs there from the start (0: none)",
    )
    swap_share: float = param(
        1.0,
        Interval(float, 0, 1, closed="right"),
        "with swaps > 0: the share of training episodes that have those swaps, chosen by a "
        "hash of the episode seed; the others have the test world's two changes (1: all)",
    )
    from_generation: int = param(
        0,
        Interval(int, 0, 10_000_000),
        "incremental evolution: the generation from which the search's episodes are these; "
        "before it they are the test world's; at it an archive search is told, and its "
        "world_change says what it does with its scores (0: from the start)",
    )


def exchanged_episodes(seeds: np.ndarray, share: float) -> np.ndarray:
    """Boolean mask: the episodes (by uint64 seed) whose food and water are exchanged. The
    splitmix64 finaliser of ``seed ^ tag``, top 53 bits as a uniform in [0, 1), below
    ``share``: a fixed property of the seed, so the same episode is exchanged on every
    worker, thread count and resume."""
    return _seed_share(seeds, share, _EXCHANGE_TAG)


def swap_world_episodes(seeds: np.ndarray, share: float) -> np.ndarray:
    """Boolean mask: the episodes (by uint64 seed) that have the training world's swaps
    (``swap_share``); the same rule as :func:`exchanged_episodes` with its own tag."""
    return _seed_share(seeds, share, _SWAP_TAG)


def _seed_share(seeds: np.ndarray, share: float, tag: np.uint64) -> np.ndarray:
    s = np.asarray(seeds, dtype=np.uint64)
    if share <= 0.0:
        return np.zeros(s.shape, dtype=bool)
    if share >= 1.0:
        return np.ones(s.shape, dtype=bool)
    return _seed_units(np.ascontiguousarray(s).reshape(-1), tag).reshape(s.shape) < share


@njit(cache=True)
def _seed_units(seeds: np.ndarray, tag: np.uint64) -> np.ndarray:
    """A uniform in [0, 1) per seed: splitmix64's output for state ``seed ^ tag``."""
    out = np.empty(seeds.size)
    for i in range(seeds.size):
        _, z = splitmix64(seeds[i] ^ tag)
        out[i] = to_unit(z)
    return out


def exchange_food_water(landmarks: np.ndarray) -> np.ndarray:
    """The layout phases (P, 3, 2) with food and water in each other's place in every one."""
    return np.ascontiguousarray(landmarks[:, [WATER, FOOD, NEST]])

"""A tiny counter-based PRNG for compiled kernels: splitmix64 (Steele, Lea & Flood 2014).

Kernels cannot take a ``numpy.random.Generator``; each (individual, episode) gets one
uint64 seed from :func:`evobrains.seeding.episode_seeds` and draws from it here. The state
is a one-element uint64 array, so a draw is a pure function of (seed, draw count): results
do not depend on threads or chunking. The same code runs in Python (``.py_func``) for the
readable test reference, giving the same numbers.
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["rng_state", "next_u64", "uniform", "randint"]

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0  # 2**-53: 53 random bits -> [0, 1)


@nb.njit(cache=True)
def rng_state(seed: np.uint64) -> np.ndarray:
    s = np.empty(1, dtype=np.uint64)
    s[0] = np.uint64(seed)
    return s


@nb.njit(cache=True)
def next_u64(state: np.ndarray) -> np.uint64:
    z = state[0] + _GOLDEN  # uint64 arithmetic wraps, as splitmix64 wants
    state[0] = z
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@nb.njit(cache=True)
def uniform(state: np.ndarray) -> float:
    """A double in [0, 1) from the top 53 bits."""
    return float(next_u64(state) >> _S11) * _INV53


@nb.njit(cache=True)
def randint(state: np.ndarray, n: int) -> int:
    """An integer in [0, n) (n >= 1); floor of uniform * n, bias below 2**-53 * n."""
    return int(uniform(state) * n)

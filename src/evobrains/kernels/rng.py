"""Random streams for compiled kernels: one splitmix64, two streams built on it.

Kernels cannot take a ``numpy.random.Generator``; each (individual, episode) gets one uint64
seed from :func:`evobrains.seeding.episode_seeds` and draws from that stream alone, so an
agent's draws never depend on the batch, the block or the thread it runs in.

* **xoshiro256**, seeded by splitmix64** (Blackman & Vigna 2018): :func:`seed_state`,
  :func:`next_u64`, :func:`uniform`, :func:`normal_pair`. State in four uint64 scalars, so a
  loop over agents keeps it in vector registers (the foraging world).
* **splitmix64 itself** (Steele, Lea & Flood 2014) as a counter-based stream:
  :func:`splitmix_state`, :func:`splitmix_next`, :func:`splitmix_uniform`,
  :func:`splitmix_randint`. State in a one-element uint64 array, so a draw is a pure function
  of (seed, draw count) and the functions can be passed the state (the transport world).

Everything is integer arithmetic on uint64 (exact, vectorisable with AVX-512) or IEEE-exact
float operations, and the Gaussian is Box-Muller on the branch-free math of
:mod:`evobrains.kernels.fastmath`, so the pure-Python references draw the same numbers.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import fastmath as fm

__all__ = [
    "splitmix64",
    "seed_state",
    "next_u64",
    "to_unit",
    "uniform",
    "normal_pair",
    "splitmix_state",
    "splitmix_next",
    "splitmix_uniform",
    "splitmix_randint",
]

_U = np.uint64
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_TWO_M53 = 1.0 / 9007199254740992.0  # 2**-53
_TWO_PI = 6.283185307179586


@njit(cache=True, inline="always")
def splitmix64(x: np.uint64) -> tuple[np.uint64, np.uint64]:
    """(next state, output) of Vigna's splitmix64."""
    x = x + _GOLDEN
    z = x
    z = (z ^ (z >> _U(30))) * _M1
    z = (z ^ (z >> _U(27))) * _M2
    return x, z ^ (z >> _U(31))


@njit(cache=True, inline="always")
def seed_state(seed: np.uint64) -> tuple[np.uint64, np.uint64, np.uint64, np.uint64]:
    """A xoshiro256** state from one uint64 (never all zero: splitmix64 outputs differ)."""
    x, s0 = splitmix64(_U(seed))
    x, s1 = splitmix64(x)
    x, s2 = splitmix64(x)
    x, s3 = splitmix64(x)
    return s0, s1, s2, s3


@njit(cache=True, inline="always")
def _rotl(x: np.uint64, k: int) -> np.uint64:
    return (x << _U(k)) | (x >> _U(64 - k))


@njit(cache=True, inline="always")
def next_u64(
    s0: np.uint64, s1: np.uint64, s2: np.uint64, s3: np.uint64
) -> tuple[np.uint64, np.uint64, np.uint64, np.uint64, np.uint64]:
    """(output, new s0..s3) of xoshiro256**."""
    out = _rotl(s1 * _U(5), 7) * _U(9)
    t = s1 << _U(17)
    s2 = s2 ^ s0
    s3 = s3 ^ s1
    s1 = s1 ^ s2
    s0 = s0 ^ s3
    s2 = s2 ^ t
    s3 = _rotl(s3, 45)
    return out, s0, s1, s2, s3


@njit(cache=True, inline="always")
def to_unit(x: np.uint64) -> float:
    """The top 53 bits as a double in [0, 1)."""
    return np.float64(x >> _U(11)) * _TWO_M53


@njit(cache=True, inline="always")
def uniform(
    s0: np.uint64, s1: np.uint64, s2: np.uint64, s3: np.uint64
) -> tuple[float, np.uint64, np.uint64, np.uint64, np.uint64]:
    """(u in [0, 1), new state)."""
    out, s0, s1, s2, s3 = next_u64(s0, s1, s2, s3)
    return to_unit(out), s0, s1, s2, s3


@njit(cache=True, inline="always", error_model="numpy")
def normal_pair(u1: float, u2: float) -> tuple[float, float]:
    """Two independent standard normals from two uniforms in [0, 1) (Box-Muller).

    ``1 - u1`` lies in (0, 1], so the log is finite.
    """
    r = np.sqrt(-2.0 * fm.log(1.0 - u1))
    s, c = fm.sincos(_TWO_PI * u2)
    return r * c, r * s


# -- splitmix64 as the stream: state in a one-element array -----------------------------------
@njit(cache=True)
def splitmix_state(seed: np.uint64) -> np.ndarray:
    """The stream's state for one uint64 seed."""
    s = np.empty(1, dtype=np.uint64)
    s[0] = np.uint64(seed)
    return s


@njit(cache=True)
def splitmix_next(state: np.ndarray) -> np.uint64:
    """The next uint64 of the stream (advances ``state``)."""
    x, out = splitmix64(state[0])
    state[0] = x
    return out


@njit(cache=True)
def splitmix_uniform(state: np.ndarray) -> float:
    """A double in [0, 1) from the top 53 bits."""
    return to_unit(splitmix_next(state))


@njit(cache=True)
def splitmix_randint(state: np.ndarray, n: int) -> int:
    """An integer in [0, n) (n >= 1); floor of uniform * n, bias below 2**-53 * n."""
    return int(splitmix_uniform(state) * n)

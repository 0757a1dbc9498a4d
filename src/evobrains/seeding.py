"""One run seed -> independent random streams, by purpose and by counters.

Every draw in evobrains comes from a stream named here. A stream is a
``numpy.random.SeedSequence`` built from the run seed, a stream tag and counters, so a value
depends only on *what* it is for (generation, individual, episode), never on the order in
which threads, chunks or backends happen to compute it (docs/architecture.md, invariant 2).

Compiled kernels cannot take a ``Generator``; they take one ``uint64`` seed per (individual,
episode) from :func:`episode_seeds` and run their own small counter-free generator
(see :mod:`evobrains.kernels.rng`).

Held-out test episodes (re-measuring an evolved controller, run reports, claims) use the
generation number :data:`TEST_GENERATION`, which no run reaches.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "ALGORITHM",
    "EPISODE",
    "WORLD",
    "TUNING",
    "BOOTSTRAP",
    "stream",
    "generator",
    "generator_from_state",
    "episode_seeds",
    "world_seed",
    "TEST_GENERATION",
    "held_out_seeds",
    "selection_seeds",
    "tuning_seeds",
    "confirmation_seeds",
]

# Stream tags: fixed forever, since changing one changes every run's results.
ALGORITHM = 0x414C47  # the evolutionary algorithm's own draws (selection, operators)
EPISODE = 0x455053  # per (generation, phase, individual, episode) rollout seeds
WORLD = 0x574C44  # layouts fixed for a whole run (the 'fixed environment')
TUNING = 0x54554E  # a hand-built controller's constants tuned per layout (report ceilings)
ACTIVE = 0x414354  # active-learning loops (example generation, network init)
BOOTSTRAP = 0x425354  # resampling a measurement (a level's bootstrap over its episodes)
TEST_GENERATION = 10**6  # the generation number of held-out test episodes


def _check_seed(seed: int) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: got {seed!r}; allowed: an integer >= 0")
    return int(seed)


def stream(seed: int, tag: int, *counters: int) -> np.random.SeedSequence:
    """The seed sequence of stream ``tag`` at ``counters`` for run ``seed``."""
    return np.random.SeedSequence([_check_seed(seed), tag, *(int(c) for c in counters)])


def generator(seed: int, tag: int = ALGORITHM, *counters: int) -> np.random.Generator:
    """A PCG64 generator on stream ``tag``; its state is JSON-able (``bit_generator.state``)."""
    return np.random.Generator(np.random.PCG64(stream(seed, tag, *counters)))


def generator_from_state(state: dict) -> np.random.Generator:
    """The generator whose ``bit_generator.state`` was ``state`` (a checkpoint's JSON)."""
    rng = np.random.Generator(np.random.PCG64())
    rng.bit_generator.state = state
    return rng


def episode_seeds(
    seed: int,
    generation: int,
    ids: np.ndarray,
    episodes: int,
    *,
    phase: int | np.ndarray = 0,
) -> np.ndarray:
    """(N, episodes) uint64 seeds for the rows ``ids`` evaluated at ``generation``/``phase``.

    The same (seed, generation, phase, id, episode) always gives the same value, whatever
    the batch it is computed in. ``phase`` may be one per row ((N,) ints): a batch whose
    rows are seeded as different phases (GAOT's deferred children,
    :class:`~evobrains.evolution.base.EvalRequest`).
    """
    ids = np.asarray(ids, dtype=np.int64).reshape(-1)
    if np.ndim(phase) > 0:
        phases = np.asarray(phase, dtype=np.int64).reshape(-1)
        if phases.shape != ids.shape:
            raise ValueError(f"phase: got {phases.size} phases; allowed: one per id ({ids.size})")
    else:
        _words(int(phase))  # a negative phase is refused even for no rows
        phases = np.full(ids.size, int(phase), dtype=np.int64)
    prefix = [*_words(_check_seed(seed)), *_words(EPISODE), *_words(int(generation))]
    if not phases.size:
        return np.empty((0, episodes), dtype=np.uint64)
    _words(int(phases.min()))
    if ids.min() < 0 or ids.max() >= 2**32 or episodes > 2**32 or phases.max() >= 2**32:
        out = np.empty((ids.size, episodes), dtype=np.uint64)
        for r, ident in enumerate(ids):  # counters of more than one word: numpy's own way
            for k in range(episodes):
                ss = stream(seed, EPISODE, generation, int(phases[r]), int(ident), k)
                out[r, k] = ss.generate_state(1, dtype=np.uint64)[0]
        return out
    return _episode_seeds(np.array(prefix, dtype=np.uint64), phases.astype(np.uint64),
                          ids.astype(np.uint64), episodes)  # fmt: skip


def _words(x: int) -> list[int]:
    """A non-negative int as SeedSequence takes it: 32-bit words, least significant first
    (0 is one word)."""
    if x < 0:
        raise ValueError(f"counter: got {x}; allowed: an integer >= 0")
    out = []
    while x > 0:
        out.append(x & 0xFFFFFFFF)
        x >>= 32
    return out or [0]


# numpy's SeedSequence (O'Neill's seed_seq hash; numpy/random/bit_generator.pyx), compiled:
# an episode seed is SeedSequence(entropy).generate_state(1, uint64)[0], one per (row,
# episode), and building thousands of SeedSequence objects a generation cost 5-8 % of a
# search's wall time. tests/test_seeding.py holds it equal to numpy's on random entropy.
_INIT_A, _MULT_A, _INIT_B, _MULT_B = 0x43B0D7E5, 0x931E8875, 0x8B51F9DD, 0x58F38DED
_MIX_L, _MIX_R, _M32 = 0xCA01F9DD, 0x4973F715, 0xFFFFFFFF


@njit(cache=True, inline="always")
def _hashmix(v: np.uint64, h: np.uint64) -> tuple[np.uint64, np.uint64]:
    v = (v ^ h) & np.uint64(_M32)
    h = (h * np.uint64(_MULT_A)) & np.uint64(_M32)
    v = (v * h) & np.uint64(_M32)
    return v ^ (v >> np.uint64(16)), h


@njit(cache=True, inline="always")
def _mix(x: np.uint64, y: np.uint64) -> np.uint64:
    r = (np.uint64(_MIX_L) * x - np.uint64(_MIX_R) * y) & np.uint64(_M32)
    return r ^ (r >> np.uint64(16))


@njit(cache=True)
def seed_sequence_u64(entropy: np.ndarray) -> np.uint64:
    """``SeedSequence(list(entropy)).generate_state(1, np.uint64)[0]`` for 32-bit words
    ``entropy`` (held in uint64), pool size 4, no spawn key."""
    pool = np.zeros(4, np.uint64)
    h = np.uint64(_INIT_A)
    n = entropy.size
    for i in range(4):
        pool[i], h = _hashmix(entropy[i] if i < n else np.uint64(0), h)
    for s in range(4):
        for d in range(4):
            if s != d:
                v, h = _hashmix(pool[s], h)
                pool[d] = _mix(pool[d], v)
    for s in range(4, n):
        for d in range(4):
            v, h = _hashmix(entropy[s], h)
            pool[d] = _mix(pool[d], v)
    hb = np.uint64(_INIT_B)
    out = np.uint64(0)
    for i in range(2):  # two 32-bit words, little-endian, make the uint64
        v = pool[i] ^ hb
        hb = (hb * np.uint64(_MULT_B)) & np.uint64(_M32)
        v = (v * hb) & np.uint64(_M32)
        out |= (v ^ (v >> np.uint64(16))) << np.uint64(32 * i)
    return out


@njit(cache=True)
def _episode_seeds(prefix: np.ndarray, phases: np.ndarray, ids: np.ndarray,
                   episodes: int) -> np.ndarray:  # fmt: skip
    """Row r's seeds: entropy ``prefix`` (seed, tag, generation), then its one-word phase,
    id and episode index (a phase per row: GAOT's deferred children in one call)."""
    p = prefix.size
    ent = np.empty(p + 3, np.uint64)
    ent[:p] = prefix
    out = np.empty((ids.size, episodes), np.uint64)
    for r in range(ids.size):
        ent[p] = phases[r]
        ent[p + 1] = ids[r]
        for k in range(episodes):
            ent[p + 2] = np.uint64(k)
            out[r, k] = seed_sequence_u64(ent)
    return out


def world_seed(seed: int, index: int = 0) -> int:
    """A uint64 seed for a layout that stays fixed across a whole run (``index`` selects one)."""
    return int(stream(seed, WORLD, index).generate_state(1, dtype=np.uint64)[0])


def held_out_seeds(seed: int, episodes: int, ident: int = 0) -> np.ndarray:
    """(episodes,) uint64 seeds of held-out test episodes of run ``seed`` for row ``ident``."""
    return episode_seeds(seed, TEST_GENERATION, np.array([ident]), episodes)[0]


def selection_seeds(seed: int, episodes: int) -> np.ndarray:
    """(episodes,) uint64 seeds on which a run chooses the genome it reports (the same
    episodes for every candidate): held out from evolution and distinct from the test
    episodes of :func:`held_out_seeds` (phase 1 of ``TEST_GENERATION``)."""
    return episode_seeds(seed, TEST_GENERATION, np.array([0]), episodes, phase=1)[0]


def tuning_seeds(seed: int, episodes: int) -> np.ndarray:
    """(episodes,) uint64 seeds on which a hand-built controller's free constants are tuned
    for run ``seed``'s layout (the tuned certificate, a per-layout ceiling): distinct from the
    test and the selection episodes (phase 2 of ``TEST_GENERATION``)."""
    return episode_seeds(seed, TEST_GENERATION, np.array([0]), episodes, phase=2)[0]


def confirmation_seeds(seed: int, episodes: int) -> np.ndarray:
    """(episodes,) uint64 seeds of a second, larger reading of a reported genome (how far
    its 20 test episodes can be trusted): distinct from the test, selection and tuning
    episodes (phase 3 of ``TEST_GENERATION``), so nothing was chosen or tuned on them."""
    return episode_seeds(seed, TEST_GENERATION, np.array([0]), episodes, phase=3)[0]

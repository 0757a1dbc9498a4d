"""One run seed -> independent random streams, by purpose and by counters.

Every draw in evobrains comes from a stream named here. A stream is a
``numpy.random.SeedSequence`` built from the run seed, a stream tag and counters, so a value
depends only on *what* it is for (generation, individual, episode), never on the order in
which threads, chunks or backends happen to compute it (DESIGN.md, invariant 2).

Compiled kernels cannot take a ``Generator``; they take one ``uint64`` seed per (individual,
episode) from :func:`episode_seeds` and run their own small counter-free generator
(see :mod:`evobrains.kernels.rng`).

Held-out test episodes (re-measuring an evolved controller, run reports, claims) use the
generation number :data:`TEST_GENERATION`, which no run reaches.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "ALGORITHM",
    "EPISODE",
    "WORLD",
    "stream",
    "generator",
    "generator_from_state",
    "episode_seeds",
    "world_seed",
    "TEST_GENERATION",
    "held_out_seeds",
    "selection_seeds",
]

# Stream tags: fixed forever, since changing one changes every run's results.
ALGORITHM = 0x414C47  # the evolutionary algorithm's own draws (selection, operators)
EPISODE = 0x455053  # per (generation, phase, individual, episode) rollout seeds
WORLD = 0x574C44  # layouts fixed for a whole run (the 'fixed environment')
ACTIVE = 0x414354  # active-learning loops (example generation, network init)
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
    phase: int = 0,
) -> np.ndarray:
    """(N, episodes) uint64 seeds for the rows ``ids`` evaluated at ``generation``/``phase``.

    The same (seed, generation, phase, id, episode) always gives the same value, whatever
    the batch it is computed in.
    """
    ids = np.asarray(ids, dtype=np.int64).reshape(-1)
    out = np.empty((ids.size, episodes), dtype=np.uint64)
    for r, ident in enumerate(ids):
        for k in range(episodes):
            ss = stream(seed, EPISODE, generation, phase, int(ident), k)
            out[r, k] = ss.generate_state(1, dtype=np.uint64)[0]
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

"""Episode seeds: the compiled SeedSequence hash gives numpy's values, for any entropy."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from evobrains import seeding


@given(st.lists(st.integers(0, 2**32 - 1), min_size=0, max_size=12))
@settings(max_examples=300, deadline=None)
def test_compiled_seed_sequence_is_numpys(words):
    want = np.random.SeedSequence(words).generate_state(1, dtype=np.uint64)[0]
    assert seeding.seed_sequence_u64(np.array(words, dtype=np.uint64)) == want


def _numpy_episode_seeds(seed, generation, ids, episodes, phase):
    return np.array(
        [[np.random.SeedSequence([seed, seeding.EPISODE, generation, phase, int(i), k])
          .generate_state(1, dtype=np.uint64)[0] for k in range(episodes)] for i in ids],
        dtype=np.uint64,
    ).reshape(len(ids), episodes)  # fmt: skip


@pytest.mark.parametrize(
    "seed, generation, phase",
    [(0, 0, 0), (7, 3, 1), (2**32 + 5, seeding.TEST_GENERATION, 1), (2**70, 2**33, 2**40)],
)
def test_episode_seeds_are_the_seed_sequences_of_their_counters(seed, generation, phase):
    ids = np.array([0, 1, 499, 2**32 - 1, 12])
    got = seeding.episode_seeds(seed, generation, ids, 3, phase=phase)
    assert got.dtype == np.uint64 and got.shape == (5, 3)
    assert np.array_equal(got, _numpy_episode_seeds(seed, generation, ids, 3, phase))


def test_counters_of_more_than_one_word_take_numpys_own_path():
    ids = np.array([2**32, 3])
    got = seeding.episode_seeds(1, 2, ids, 2)
    assert np.array_equal(got, _numpy_episode_seeds(1, 2, ids, 2, 0))
    assert seeding.episode_seeds(1, 2, np.array([], dtype=np.int64), 4).shape == (0, 4)


def test_bad_counters_are_refused():
    with pytest.raises(ValueError, match="seed"):
        seeding.episode_seeds(-1, 0, np.array([0]), 1)
    with pytest.raises(ValueError):
        seeding.episode_seeds(1, -3, np.array([0]), 1)
    with pytest.raises(ValueError):
        seeding.episode_seeds(1, 0, np.array([-2]), 1)


def test_episode_seeds_with_a_phase_per_row_are_each_rows_own():
    ids = np.array([4, 0, 7, 4, 2])
    phases = np.array([0, 1, 0, 3, 1])
    got = seeding.episode_seeds(11, 6, ids, 3, phase=phases)
    for r in range(ids.size):
        np.testing.assert_array_equal(
            got[r], seeding.episode_seeds(11, 6, ids[r : r + 1], 3, phase=int(phases[r]))[0]
        )
        np.testing.assert_array_equal(
            got[r], _numpy_episode_seeds(11, 6, ids[r : r + 1], 3, int(phases[r]))[0]
        )
    # a phase or id of two words: numpy's own path, row by row, the same values
    big = seeding.episode_seeds(11, 6, np.array([2**32, 1]), 2, phase=np.array([2**33, 2]))
    np.testing.assert_array_equal(big[0], _numpy_episode_seeds(11, 6, [2**32], 2, 2**33)[0])
    np.testing.assert_array_equal(big[1], _numpy_episode_seeds(11, 6, [1], 2, 2)[0])
    with pytest.raises(ValueError, match="counter: got -1"):
        seeding.episode_seeds(11, 6, ids, 3, phase=np.array([0, 1, -1, 0, 0]))
    with pytest.raises(ValueError, match="phase: got 2 phases"):
        seeding.episode_seeds(11, 6, ids, 3, phase=phases[:2])

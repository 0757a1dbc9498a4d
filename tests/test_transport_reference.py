"""The compiled transport kernel against its pure-Python twin (``worlds/transport/reference.py``),
bit for bit, as the foraging kernel is checked against ``worlds/foraging/reference.py``."""

from __future__ import annotations

import numpy as np
import pytest

from evobrains.brains.multinet import MultinetParams
from evobrains.worlds.transport import TransportParams, TransportProblem


@pytest.mark.parametrize(("seed", "s_saturation"), [(3, 1.0), (11, 1.0), (5, 0.3)])
def test_kernel_matches_reference(seed, s_saturation):
    world = TransportParams(
        steps=6, n_robots=3, width=16, height=20, table_gap=10, s_saturation=s_saturation
    )
    brain = MultinetParams(rings=3, per_ring=8, som_rows=3, som_cols=3, max_iterations=8)
    problem = TransportProblem(world, brain)
    genome = problem.layout.random(np.random.default_rng(seed), 1)[0]
    # a chaotic-leaning parameter set, so the settling loop runs to the cap sometimes
    genome[problem.layout.slice("eps")] = 0.02
    genome[problem.layout.slice("k")] = 0.7
    ref = problem.reference_trace(genome, seed)
    tr = problem.trace(genome, seed)
    np.testing.assert_array_equal(tr["positions"], ref["positions"])
    np.testing.assert_array_equal(tr["robot_fitness"], ref["robot_fitness"])
    assert tr["iterations"].max() > 1
    # robot 0's recurrent weights after the episode, replayed from the trace (eq. 3)
    learned = problem.learned_weights(genome, tr)
    np.testing.assert_array_equal(learned, ref["weights0"])
    assert not np.array_equal(learned, problem.initial_weights(genome))

"""The compiled rollout's visit counts equal the ones read from its traces."""

import numpy as np

from evobrains.interop import problem_for
from evobrains.worlds.foraging import episode_stats, nest_alternation


def test_visit_counts_match_traces():
    pr = problem_for("foraging-lrnn-changing", seed=3)
    rng = np.random.default_rng(0)
    g = pr.layout.random(rng, 40)
    # a certificate-like genome visits a lot; random ones give the no-visit edge cases
    from evobrains.experiments.capi_doya_2005.certificates import lrnn_certificate

    g = np.vstack([g, np.repeat(lrnn_certificate()[None], 8, axis=0)])
    seeds = rng.integers(0, 2**63, size=(g.shape[0], 2), dtype=np.uint64)
    f, counts = pr.evaluate_visits(g, seeds)
    assert np.array_equal(f, pr.evaluate(g, seeds))
    tb = pr.trace_batch(np.repeat(g, 2, axis=0), seeds.reshape(-1))
    flat = counts.reshape(-1, 4)
    for r in range(flat.shape[0]):
        visit, goal = tb["visit"][r], tb["goal"][r]
        es = episode_stats({"visit": visit, "goal": goal, "fitness": tb["fitness"][r]})
        assert (es["correct_visits"], es["wrong_visits"]) == (flat[r, 0], flat[r, 1])
        alt = nest_alternation(visit[visit >= 0])
        if flat[r, 2] < 1:
            assert np.isnan(alt) or flat[r, 2] == 0
        else:
            assert alt == flat[r, 3] / flat[r, 2]
    assert flat[:, 2].sum() > 100  # the certificate's episodes exercise the alternation count

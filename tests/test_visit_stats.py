"""The compiled rollout's visit counts equal the ones read from its traces."""

import numpy as np

from evobrains.interop import problem_for
from evobrains.worlds.foraging import episode_stats, nest_alternation, swap_first_visit
from evobrains.worlds.foraging import layout_phases as _phase
from evobrains.worlds.foraging.brain_rollout import N_VISIT_STATS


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
    flat = counts.reshape(-1, N_VISIT_STATS)
    phase = _phase(tb["landmarks"])
    assert phase[-1] == 2  # the test world swaps food and water at T/3 and back at 2T/3
    for r in range(flat.shape[0]):
        visit, goal = tb["visit"][r], tb["goal"][r]
        assert swap_first_visit(visit, goal, phase) == (flat[r, 4], flat[r, 5])
        es = episode_stats({"visit": visit, "goal": goal, "fitness": tb["fitness"][r]})
        assert (es["correct_visits"], es["wrong_visits"]) == (flat[r, 0], flat[r, 1])
        alt = nest_alternation(visit[visit >= 0])
        if flat[r, 2] < 1:
            assert np.isnan(alt) or flat[r, 2] == 0
        else:
            assert alt == flat[r, 3] / flat[r, 2]
    assert flat[:, 2].sum() > 100  # the certificate's episodes exercise the alternation count
    # the certificate goes by the colour: most first visits after a swap are right; random
    # genomes seldom visit at all
    cert = flat[-16:].sum(axis=0)
    assert cert[4] >= 8 and cert[5] >= 0.75 * cert[4], cert[4:6]
    assert flat[:-16, 5].sum() < flat[:-16, 4].sum()


def _mutual_information_ratio(pattern: np.ndarray, goal: np.ndarray) -> float:
    """The readable twin: I(pattern; goal) / H(goal) from the empirical distribution."""
    n = pattern.size
    pairs, cnt = np.unique(np.stack([pattern, goal]), axis=1, return_counts=True)
    pm = {p: np.mean(pattern == p) for p in np.unique(pattern)}
    pg = {q: np.mean(goal == q) for q in np.unique(goal)}
    mi = sum(c / n * np.log((c / n) / (pm[p] * pg[q])) for (p, q), c in zip(pairs.T, cnt))
    hg = -sum(v * np.log(v) for v in pg.values())
    return 0.0 if hg <= 1e-12 else float(mi / hg)


def test_memory_goal_counts_match_traces():
    from evobrains.experiments.capi_doya_2005.certificates import lrnn_certificate
    from evobrains.worlds.foraging import memory_information

    pr = problem_for("foraging-lrnn-changing", seed=3)
    rng = np.random.default_rng(1)
    g = np.vstack([pr.layout.random(rng, 30), lrnn_certificate()[None].repeat(3, axis=0)])
    seeds = rng.integers(0, 2**63, size=(g.shape[0], 2), dtype=np.uint64)
    f, counts = pr.evaluate_visits(g, seeds, memory=True)
    f4, counts4 = pr.evaluate_visits(g, seeds)
    assert np.array_equal(f, f4) and np.array_equal(counts[..., :N_VISIT_STATS], counts4)
    assert counts.shape[2] == N_VISIT_STATS + 4 * 2**5
    tb = pr.trace_batch(np.repeat(g, 2, axis=0), seeds.reshape(-1))
    flat = counts.reshape(g.shape[0] * 2, -1)
    for r in range(flat.shape[0]):
        bits = (tb["memory"][r] >= 0.5).astype(int)  # unused units stay 0 in the trace
        pattern = (bits * (1 << np.arange(bits.shape[1]))).sum(axis=1)
        want = np.zeros((32, 4), np.int64)
        np.add.at(want, (pattern, tb["goal"][r]), 1)
        assert np.array_equal(flat[r, N_VISIT_STATS:].reshape(32, 4), want)
        got = float(memory_information(flat[r]))
        assert abs(got - _mutual_information_ratio(pattern, tb["goal"][r])) < 1e-9
    # the certificate's two flip-flops tell the goal; pooled over its episodes: 1
    cert = memory_information(counts[-3:].sum(axis=(0, 1)))
    assert cert > 0.999
    assert np.median(memory_information(counts[:30].sum(axis=1))) < 0.5


def test_behaviour_table_chooses_the_descriptors(tmp_path):
    import pytest

    from evobrains.config import load_config
    from evobrains.params import ConfigError
    from evobrains.worlds.foraging import memory_information

    (tmp_path / "m.toml").write_text(
        'extends = "foraging-lrnn-changing-strong"\n[map_elites]\ndescriptors = 3\n'
        '[behaviour]\ndescriptors = ["memory_information", "nest_alternation", '
        '"in_order_visits"]\n'
    )
    pr3 = problem_for(load_config(tmp_path / "m.toml"), seed=2)
    pr2 = problem_for("foraging-lrnn-changing", seed=2)  # the default pair
    assert pr2.descriptor_names == ("nest_alternation", "in_order_visits")
    rng = np.random.default_rng(4)
    g = pr2.layout.random(rng, 12)
    seeds = rng.integers(0, 2**63, size=(12, 3), dtype=np.uint64)
    f2, d2 = pr2.evaluate_descriptors(g, seeds)
    f3, d3 = pr3.evaluate_descriptors(g, seeds)
    _, counts = pr3.evaluate_visits(g, seeds, memory=True)
    assert np.array_equal(f2, f3) and np.array_equal(d3[:, 1:], d2)
    assert np.array_equal(d3[:, 0], memory_information(counts.sum(axis=1)))
    (tmp_path / "bad.toml").write_text(
        'extends = "foraging-lrnn-changing"\n[behaviour]\ndescriptors = ["in_order"]\n'
    )
    with pytest.raises(ConfigError, match="behaviour.descriptors: got"):
        load_config(tmp_path / "bad.toml")


def test_swap_counts_follow_every_change_of_layout():
    """Training worlds with more swaps arm the count at each of them; a fixed world never."""
    from evobrains.experiments.capi_doya_2005.certificates import lrnn_certificate
    from evobrains.worlds.foraging import ForagingProblem

    base = problem_for("foraging-lrnn-changing", seed=5)
    g = np.repeat(lrnn_certificate()[None], 6, axis=0)
    seeds = np.arange(6, dtype=np.uint64)[:, None] + np.uint64(11)
    pr = ForagingProblem(base.world, base.brain_params, seed=5, training_swaps=5)
    _, counts = pr.evaluate_visits(g, seeds)
    tb = pr.trace_batch(g, seeds.reshape(-1))
    phase = _phase(tb["landmarks"])
    assert phase[-1] == 5
    for r in range(6):
        assert swap_first_visit(tb["visit"][r], tb["goal"][r], phase) == tuple(counts[r, 0, 4:6])
    assert counts[:, 0, 4].sum() >= 6  # some of the 30 changes come while the goal is F or W
    fixed = problem_for("foraging-lrnn-fixed", seed=5)
    _, still = fixed.evaluate_visits(g, seeds)
    assert not still[..., 4:6].any()


def test_a_brain_without_memory_units_counts_its_hidden_units_as_its_state():
    """The GRNN's state is its hidden (context) layer: memory=True counts its hidden units'
    on/off pattern against the goal, so memory_information is a real descriptor for it
    (it was 0 for every GRNN, its dummy memory row never set)."""
    from evobrains.worlds.foraging import memory_information

    pr = problem_for("foraging-grnn-changing", seed=5)
    assert pr.state_units == pr.packing.H == 5
    rng = np.random.default_rng(2)
    g = pr.layout.random(rng, 12)
    seeds = rng.integers(0, 2**63, size=(12, 2), dtype=np.uint64)
    f, counts = pr.evaluate_visits(g, seeds, memory=True)
    f4, counts4 = pr.evaluate_visits(g, seeds)
    assert np.array_equal(f, f4) and np.array_equal(counts[..., :N_VISIT_STATS], counts4)
    assert counts.shape[2] == N_VISIT_STATS + 4 * 2**5
    tb = pr.trace_batch(np.repeat(g, 2, axis=0), seeds.reshape(-1))
    flat = counts.reshape(24, -1)
    for r in range(24):
        bits = (tb["hidden"][r] >= 0.5).astype(int)  # unused units: 0 in the trace
        pattern = (bits * (1 << np.arange(bits.shape[1]))).sum(axis=1)
        want = np.zeros((32, 4), np.int64)
        np.add.at(want, (pattern, tb["goal"][r]), 1)
        assert np.array_equal(flat[r, N_VISIT_STATS:].reshape(32, 4), want)
        assert (
            abs(memory_information(flat[r]) - _mutual_information_ratio(pattern, tb["goal"][r]))
            < 1e-9
        )
    assert np.max(memory_information(counts.sum(axis=1))) > 0  # no longer 0 for every GRNN
    lrnn = problem_for("foraging-lrnn-changing", seed=5)
    assert lrnn.state_units == lrnn.packing.M  # the LRNN's: its memory units, as before

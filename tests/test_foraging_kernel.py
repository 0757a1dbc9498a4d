"""The compiled foraging kernel against the pure-Python reference, and its determinism."""

import math

import numba
import numpy as np
import pytest

from evobrains import seeding
from evobrains.brains import PACKED_BRAINS, BrainParams
from evobrains.evolution import GaotGA, GaotParams
from evobrains.kernels import fastmath as fm
from evobrains.worlds.foraging import ForagingParams, ForagingProblem

TRACE_KEYS = ("pose", "inputs", "hidden", "memory", "outputs", "reward", "goal", "visit")

VARIANTS = {
    "fixed": {},
    "changing": {"environment": "changing"},
    "relocate": {"environment": "changing", "change": "relocate"},
    "2tactile-no-nest-reward": {"tactile_units": 2, "nest_reward": False,
                                "environment": "changing"},
    "90ms": {"control_period": 0.09, "lifetime": 18.0},
    "nest-start-narrow-view": {"sequence_start": "nest", "view_angle": 60.0},
    "training-swaps": {"environment": "changing", "training_swaps": 5},
}  # fmt: skip


def _problem(brain, seed=3, training_swaps=0, **world):
    world.setdefault("lifetime", 10.0)  # T = 200 steps
    return ForagingProblem(ForagingParams(**world), BrainParams(name=brain), seed,
                           training_swaps=training_swaps)  # fmt: skip


def _active_rows(pr, n_pool=300, n_pick=4):
    """Genomes whose episodes do something (visits), plus one random one."""
    g = pr.layout.random(np.random.default_rng(5), n_pool)
    seeds = seeding.episode_seeds(1, 0, np.arange(n_pool), 1)
    tb = pr.trace_batch(g, seeds[:, 0])
    visits = (tb["visit"] >= 0).sum(axis=1)
    rows = list(np.argsort(-visits, kind="stable")[: n_pick - 1]) + [n_pool - 1]
    assert visits[rows[0]] >= 2  # the check would be weak without visits
    return (
        g[rows],
        seeds[rows, 0],
        {k: (v if k in ("t", "landmarks") else v[rows]) for k, v in tb.items()},
    )


def _assert_same(kernel_tr, ref, r):
    d = None
    for k in TRACE_KEYS:
        a, b = kernel_tr[k][r], ref[k]
        if k in ("hidden", "memory"):
            a = a[:, : b.shape[1]]
        assert a.shape == b.shape, k
        assert np.array_equal(a, b), (k, np.argwhere(a != b)[:3], d)
    assert kernel_tr["fitness"][r] == ref["fitness"]


@pytest.mark.parametrize("variant", list(VARIANTS))
@pytest.mark.parametrize("brain", PACKED_BRAINS)
def test_kernel_matches_reference(brain, variant):
    pr = _problem(brain, **VARIANTS[variant])
    g, seeds, tb = _active_rows(pr)
    fit = pr.evaluate(g, seeds[:, None])[:, 0]
    np.testing.assert_array_equal(fit, tb["fitness"])  # evaluate == trace run
    for r in range(len(seeds)):
        _assert_same(tb, pr.reference_trace(g[r], int(seeds[r])), r)


@pytest.mark.parametrize("policy", ["scripted", "idle"])
def test_policies_match_reference(policy):
    pr = _problem("lrnn", environment="changing")
    tb = pr.trace_batch(None, np.arange(3), policy=policy)
    for r in range(3):
        ref = pr.reference_trace(None, r, policy=policy)
        for k in ("pose", "inputs", "reward", "goal", "visit"):
            assert np.array_equal(tb[k][r], ref[k]), k


def test_full_length_episode_matches_reference():
    pr = _problem("lrnn", lifetime=100.0, environment="changing")
    assert pr.consts.steps == 2000
    g, seeds, tb = _active_rows(pr, n_pool=100, n_pick=2)
    for r in range(2):
        _assert_same(tb, pr.reference_trace(g[r], int(seeds[r])), r)


def test_bit_identical_threads_and_chunking():
    pr = _problem("lrnn", environment="changing")
    g = pr.layout.random(np.random.default_rng(0), 300)
    seeds = seeding.episode_seeds(9, 2, np.arange(300), 2)
    prev = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = pr.evaluate(g, seeds)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = pr.evaluate(g, seeds)
    finally:
        numba.set_num_threads(prev)
    np.testing.assert_array_equal(one, two)
    assert np.abs(one).sum() > 0
    for block in (1, 7, 64, 1000):
        pr.block_size = block
        np.testing.assert_array_equal(pr.evaluate(g, seeds), one)
    perm = np.random.default_rng(1).permutation(300)
    np.testing.assert_array_equal(pr.evaluate(g[perm], seeds[perm]), one[perm])
    np.testing.assert_array_equal(pr.evaluate(g[:5], seeds[:5]), one[:5])
    assert not np.array_equal(one[:, 0], one[:, 1])  # episodes differ by seed


def test_a_small_batch_is_shared_among_the_threads():
    from evobrains.kernels.lanes import share_block

    prev = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        assert [share_block(r, 128) for r in (1, 18, 1000)] == [1, 18, 128]
        if numba.config.NUMBA_NUM_THREADS >= 2:
            numba.set_num_threads(2)
            # 18 rows: two blocks of 9, not one of 18 on one thread; 1000: blocks of 128
            assert [share_block(r, 128) for r in (1, 2, 18, 19, 300, 1000)] == [
                1, 1, 9, 10, 128, 128]  # fmt: skip
            assert share_block(18, 4) == 4
    finally:
        numba.set_num_threads(prev)


def test_stack_rows_are_zeroed_c_arrays_and_bound_the_block():
    """The brain's rows on the stack: zeros, C order, writable inside the function; a block
    whose rows would pass STACK_BYTES is cut (an LRNN's 128 is not; a wide brain's is)."""
    from numba import njit

    from evobrains.kernels.stack import stack_zeros_2d
    from evobrains.worlds.foraging.brain_rollout import STACK_BYTES, stack_block

    @njit
    def fill(r, c):
        a = stack_zeros_2d(r, c)
        zero = True
        for i in range(r):
            for j in range(c):
                zero = zero and a[i, j] == 0.0
                a[i, j] = i * c + j
        return zero, a.copy(), a.strides[0]

    zero, a, stride0 = fill(3, 5)
    assert zero and stride0 == 5 * 8
    np.testing.assert_array_equal(a, np.arange(15.0).reshape(3, 5))
    assert stack_block(128, (7, 2, 5, 5)) == 128
    assert stack_block(4096, (7, 2, 5, 5)) == STACK_BYTES // (8 * 30)
    assert stack_block(128, (7, 2, 500, 500)) == STACK_BYTES // (8 * 2010)
    assert stack_block(128, (7, 2, 10**6, 1)) == 1


def test_padded_blocks_give_each_row_its_own_numbers():
    """Blocks short of a whole vector are padded with copies; fitness and visit counts of
    every row are what it gets alone (a block of one row is never padded)."""
    pr = _problem("lrnn", environment="changing")
    g = pr.layout.random(np.random.default_rng(4), 11)
    seeds = seeding.episode_seeds(2, 1, np.arange(11), 1)
    batch = pr.evaluate_visits(g, seeds)
    pr.block_size = 1
    alone = pr.evaluate_visits(g, seeds)
    for a, b in zip(batch, alone):
        np.testing.assert_array_equal(a, b)
    assert np.abs(alone[0]).sum() > 0 and np.abs(alone[1]).sum() > 0


def test_ga_loop_improves():
    pr = _problem("ffnn", lifetime=20.0)
    ga = GaotGA(pr.layout, GaotParams(), population=60, generations=6,
                rng=seeding.generator(3))  # fmt: skip
    first = None
    while not ga.done:
        req = ga.ask()
        seeds = req.episode_seeds(3, 1)
        stats = ga.tell(pr.evaluate(req.genomes, seeds).mean(axis=1))
        if stats is not None and first is None:
            first = stats
    assert stats.best >= first.best and stats.mean > first.mean


def test_fastmath_accuracy_and_python_equality():
    rng = np.random.default_rng(0)
    x = rng.uniform(-40, 40, 2000)
    ex = np.array([fm.exp(v) for v in x])
    assert np.max(np.abs(ex - np.exp(x)) / np.exp(x)) < 4e-16
    u = rng.uniform(1e-300, 1, 2000)
    assert np.max(np.abs(np.array([fm.log(v) for v in u]) - np.log(u))) < 1e-15 * 700
    a = rng.uniform(-30, 30, 2000)
    sc = np.array([fm.sincos(v) for v in a])
    assert np.max(np.abs(sc[:, 0] - np.sin(a))) < 4e-16
    assert np.max(np.abs(sc[:, 1] - np.cos(a))) < 4e-16
    yy, xx = rng.normal(size=2000), rng.normal(size=2000)
    at = np.array([fm.atan2(p, q) for p, q in zip(yy, xx)])
    assert np.max(np.abs(at - np.arctan2(yy, xx))) < 1e-15
    assert fm.atan2(0.0, 0.0) == 0.0 and fm.atan2(1.0, 0.0) == math.pi / 2
    # a vectorised loop gives the bits of one-at-a-time calls (no FMA contraction)
    out = np.empty_like(x)
    _sigmoid_loop(x, out)
    assert np.array_equal(out, [fm.sigmoid(v) for v in x])


@numba.njit(error_model="numpy")
def _sigmoid_loop(x, out):
    for i in range(x.size):
        out[i] = fm.sigmoid(x[i])

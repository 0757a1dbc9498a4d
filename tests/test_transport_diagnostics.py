"""The reproduction's diagnostics: out-of-sight layouts, winner and RNN periods, Lyapunov
exponents with given weights."""

from __future__ import annotations

import numpy as np
import pytest

from evobrains.brains.multinet import MultinetParams
from evobrains.experiments.zhang_transport.claims import (
    rnn_period,
    settle_events,
    start_out_of_sight,
    winner_period,
)
from evobrains.worlds.transport import TransportParams, TransportProblem

SMALL_BRAIN = MultinetParams(rings=3, per_ring=8, som_rows=3, som_cols=3, max_iterations=10)


def test_winner_period_by_hand():
    assert winner_period(np.array([5] * 12 + [-1] * 3)) == 1
    assert winner_period(np.array([1, 2, 3] + [4, 7] * 6)) == 2
    assert winner_period(np.array([0, 1, 2] * 4 + [0])) == 3
    assert winner_period(np.arange(12)) == 0  # aperiodic
    assert winner_period(np.array([3] * 5 + [-1] * 10)) == 0  # settled early: too short


def test_settle_events_by_hand():
    pad = [-1] * 6
    rows = np.array(
        [
            [1, 2, 3, 3, 3, 3] + pad,  # two changes, then held 4: Fig. 10-like
            [1, 2, 2, 2, 2, 2] + pad,  # one change only
            [1, 2, 1, 3, 3, 3] + pad,  # held 3 < k
            [4] * 12,  # never changed
            [1, 2] * 6,  # oscillates to the cap
        ]
    )
    np.testing.assert_array_equal(settle_events(rows, 4), [True, False, False, False, False])
    assert settle_events(rows, 3).tolist() == [True, False, True, False, False]


def test_saturating_s_caps_the_movement_reward():
    brain = SMALL_BRAIN
    pos = np.array([[0, 0]])
    tc = TransportParams(steps=50, s_saturation=0.5).consts(brain)
    from evobrains.worlds.transport.physics import robot_fitness

    f25, _ = robot_fitness(0, pos, 10, 14, tc, 0.0, 25.0, 0.0)
    f50, _ = robot_fitness(0, pos, 10, 14, tc, 0.0, 50.0, 0.0)
    assert f25 == f50  # no reward past 25 of 50 steps moved
    f10, _ = robot_fitness(0, pos, 10, 14, tc, 0.0, 10.0, 0.0)
    full = TransportParams(steps=50).consts(brain)
    assert f10 < f25 and robot_fitness(0, pos, 10, 14, full, 0.0, 50.0, 0.0)[0] > f50


def test_start_out_of_sight_follows_sight_range():
    seeds = np.arange(40, dtype=np.uint64)
    far = TransportProblem(TransportParams(sight_range=40), SMALL_BRAIN)
    near = TransportProblem(TransportParams(sight_range=5), SMALL_BRAIN)
    assert np.all(start_out_of_sight(far, seeds) == 0)
    # the table stands table_gap + 1 = 13 or more rows above every robot
    assert np.all(start_out_of_sight(near, seeds) == 1)
    mid = start_out_of_sight(TransportProblem(TransportParams(sight_range=16), SMALL_BRAIN), seeds)
    assert mid.shape == (40,) and np.all((0 <= mid) & (mid <= 1))
    # agrees with the penalty the kernel counts before the first move: a trace of a team
    # that never moves (all initial Cognitron weights favour 'stay')
    p = TransportProblem(TransportParams(steps=3, sight_range=16), SMALL_BRAIN)
    g = p.layout.random(np.random.default_rng(0), 1)[0]
    u0 = np.zeros((SMALL_BRAIN.n_som, 9))
    u0[:, 8] = 1.0
    g[p.layout.slice("u0")] = u0.ravel()
    g[p.layout.slice("out_rate")] = 0.0
    for s in range(40):
        tr = p.trace(g, s)
        assert tr["penalties"][0, :, 2].mean() == start_out_of_sight(p, np.array([s]))[0]


def test_rnn_period_fixed_point_and_lyapunov_with_weights():
    p = TransportProblem(TransportParams(steps=5), SMALL_BRAIN)
    g = p.layout.random(np.random.default_rng(1), 1)[0]
    g[p.layout.slice("eps")] = 0.1  # shallow, weakly coupled, no refractoriness
    g[p.layout.slice("alpha")] = 0.2
    g[p.layout.slice("w_exc")] = 0.0
    g[p.layout.slice("w_inh")] = 0.0
    inp = np.full((2, 24), 0.3)
    assert rnn_period(p, g, inp).tolist() == [1, 1]
    w0 = p.initial_weights(g)
    assert np.all(w0 == 0)
    lam = p.lyapunov(g, inp)
    np.testing.assert_array_equal(p.lyapunov(g, inp, weights=w0), lam)
    assert np.all(lam < 0)
    with pytest.raises(ValueError, match="weights"):
        p.lyapunov(g, inp, weights=np.zeros(3))

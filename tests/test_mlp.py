import numpy as np
import pytest

from evobrains.brains.mlp import (
    MLP,
    MLPParams,
    MLPWeights,
    init_weights,
    loss_and_grads,
    momentum_step,
    predict,
    train_epochs,
    train_online,
)
from evobrains.params import ConfigError


def _problem(seed=0, n=7, n_in=5, n_out=3):
    rng = np.random.default_rng(seed)
    rows = rng.choice(2**n_in, size=n, replace=False)  # distinct inputs: a consistent mapping
    X = ((rows[:, None] >> np.arange(n_in)) & 1).astype(float)
    T = (rng.random((n, n_out)) < 0.5).astype(float)
    return X, T


def test_backprop_matches_numerical_gradients():
    X, T = _problem()
    w = init_weights(np.random.default_rng(1), 5, 4, 3, scale=2.0)
    w = w._replace(b1=np.random.default_rng(2).normal(size=4), b2=np.full(3, 0.3))
    _, g = loss_and_grads(w, X, T)
    eps = 1e-6
    for k in range(4):
        num = np.zeros_like(w[k])
        for i in np.ndindex(w[k].shape):
            parts = [a.copy() for a in w]
            parts[k][i] += eps
            up = loss_and_grads(MLPWeights(*parts), X, T)[0]
            parts[k][i] -= 2 * eps
            down = loss_and_grads(MLPWeights(*parts), X, T)[0]
            num[i] = (up - down) / (2 * eps)
        assert np.allclose(g[k], num, atol=1e-8, rtol=1e-5), MLPWeights._fields[k]


def test_momentum_step_by_hand():
    w = MLPWeights(np.ones((1, 1)), np.zeros(1), np.ones((1, 1)), np.zeros(1))
    v = w.map(lambda a: np.full_like(a, 0.5))
    g = w.map(lambda a: np.full_like(a, 2.0))
    w2, v2 = momentum_step(w, v, g, lr=0.1, momentum=0.9)
    assert np.allclose(v2.w1, 0.9 * 0.5 - 0.1 * 2.0)
    assert np.allclose(w2.w1, 1.0 + 0.25)
    assert np.allclose(w2.b1, 0.25)


def test_train_epochs_is_repeated_momentum_steps():
    X, T = _problem(3)
    w0 = init_weights(np.random.default_rng(4), 5, 6, 3)
    v0 = w0.map(np.zeros_like)
    w, v = w0, v0
    for _ in range(5):
        _, g = loss_and_grads(w, X, T)
        w, v = momentum_step(w, v, g, lr=0.7, momentum=0.8)
    wt, vt, res = train_epochs(w0, v0, X, T, lr=0.7, momentum=0.8, max_epochs=5, tolerance=None)
    assert res.epochs == 5 and not res.accepted
    for a, b in zip(w, wt):
        assert np.allclose(a, b)
    for a, b in zip(v, vt):
        assert np.allclose(a, b)
    assert np.allclose(w0.w1, init_weights(np.random.default_rng(4), 5, 6, 3).w1)  # not mutated


def test_training_continues_where_it_stopped():
    X, T = _problem(5)
    a = MLP(5, 3, params=MLPParams(hidden=6), rng=np.random.default_rng(9))
    b = MLP(5, 3, params=MLPParams(hidden=6), rng=np.random.default_rng(9))
    a.fit(X, T, max_epochs=30, tolerance=None)
    a.fit(X, T, max_epochs=30, tolerance=None)
    b.fit(X, T, max_epochs=60, tolerance=None)
    # Equal only if both weights and the momentum buffer carry over between fits.
    assert np.allclose(a.predict(X), b.predict(X))
    assert a.epochs == b.epochs == 60
    assert np.abs(a.velocity.w1).sum() > 0


def test_training_grows_with_the_set_and_reaches_acceptance():
    X, T = _problem(6, n=12)
    # Plain backprop leaves one output saturated at the wrong value here (a flat spot);
    # Fahlman's offset on the derivative lets it recover.
    p = MLPParams(hidden=12, learning_rate=3.0, flat_spot=0.1)
    net = MLP(5, 3, params=p, rng=np.random.default_rng(0))
    r1 = net.fit(X[:4], T[:4], max_epochs=5000)
    assert r1.accepted and r1.max_error < 0.4
    again = net.fit(X[:4], T[:4], max_epochs=5000)
    assert again.accepted and again.epochs == 0  # already acceptable: no update
    r2 = net.fit(X, T, max_epochs=20000)
    assert r2.accepted
    assert np.all(np.abs(net.predict(X) - T) < 0.4)


def test_deterministic_given_the_generator():
    X, T = _problem()
    outs = []
    for seed in (1, 1, 2):
        net = MLP(5, 3, rng=np.random.default_rng(seed))
        net.fit(X, T, max_epochs=20)
        outs.append(net.predict(X))
    assert np.array_equal(outs[0], outs[1])
    assert not np.allclose(outs[0], outs[2])


def test_state_round_trip_and_shapes():
    X, T = _problem()
    net = MLP(5, 3, rng=np.random.default_rng(0))
    net.fit(X, T, max_epochs=7)
    other = MLP.from_state({k: v.copy() for k, v in net.state().items()}, params=net.params)
    assert np.array_equal(other.predict(X), net.predict(X)) and other.epochs == 7
    assert net.predict(X).shape == (7, 3)
    assert np.allclose(predict(net.weights, X), net.predict(X))
    with pytest.raises(ValueError, match=r"X: got shape \(7, 4\); allowed: \(N, 5\)"):
        net.predict(X[:, :4])
    with pytest.raises(ValueError, match="T: got shape"):
        net.fit(X, T[:, :2], max_epochs=1)
    with pytest.raises(ConfigError, match="momentum: got 1.0"):
        MLPParams(momentum=1.0)


def test_flat_spot_offsets_the_output_delta():
    X, T = _problem(2)
    w = init_weights(np.random.default_rng(1), 5, 4, 3)
    _, g0 = loss_and_grads(w, X, T)
    _, g1 = loss_and_grads(w, X, T, flat_spot=0.1)
    h = 1.0 / (1.0 + np.exp(-(X @ w.w1 + w.b1)))
    y = predict(w, X)
    assert np.allclose(g1.b2 - g0.b2, 0.1 * (y - T).sum(axis=0) / len(X))
    assert np.allclose(g1.w2 - g0.w2, h.T @ (0.1 * (y - T) / len(X)))


def _online_reference(w, v, X, T, *, lr, momentum, epochs, seed):
    """Online backprop, one example at a time in numpy: the kernel's reference."""
    w, v = w.copy(), v.copy()
    mask = (1 << 64) - 1
    state = seed
    order = list(range(X.shape[0]))
    for _ in range(epochs):
        for r in range(len(order) - 1, 0, -1):  # Fisher-Yates driven by splitmix64
            state = (state + 0x9E3779B97F4A7C15) & mask
            z = state
            z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
            z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
            z ^= z >> 31
            q = z % (r + 1)
            order[r], order[q] = order[q], order[r]
        for r in order:
            _, g = loss_and_grads(w, X[r : r + 1], T[r : r + 1])
            w, v = momentum_step(w, v, g, lr=lr, momentum=momentum)
    return w, v


def test_online_kernel_matches_its_reference_and_accepts():
    X, T = _problem(3, n=9)
    w = init_weights(np.random.default_rng(1), 5, 7, 3)
    v = w.map(np.zeros_like)
    got_w, got_v, res = train_online(
        w, v, X, T, lr=0.3, momentum=0.8, max_epochs=6, tolerance=None, seed=11
    )
    ref_w, ref_v = _online_reference(w, v, X, T, lr=0.3, momentum=0.8, epochs=6, seed=11)
    assert res.epochs == 6 and not res.accepted
    for a, b in zip((*got_w, *got_v), (*ref_w, *ref_v)):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(res.loss, loss_and_grads(got_w, X, T)[0], rtol=1e-9)
    # Online learning through the MLP class, until the acceptance test passes; both tests.
    p = MLPParams(hidden=12, learning_rate=0.5, momentum=0.5, update="online")
    net = MLP(5, 3, params=p, rng=np.random.default_rng(0))
    r = net.fit(X, T, max_epochs=3000)
    assert r.accepted and np.all(np.abs(net.predict(X) - T) < 0.4)
    net = MLP(5, 3, params=p, rng=np.random.default_rng(0))
    r = net.fit(X, T, max_epochs=3000, tolerance=0.1, accept="bit_rate")
    wrong = np.mean((net.predict(X) >= 0.5) != (T >= 0.5))
    assert r.accepted and wrong <= 0.1 and r.max_error >= 0.0
    w2, _, r2 = train_epochs(
        w, v, X, T, lr=1.0, momentum=0.5, max_epochs=3000, tolerance=0.2, accept="bit_rate"
    )
    assert r2.accepted and np.mean((predict(w2, X) >= 0.5) != (T >= 0.5)) <= 0.2
    with pytest.raises(ConfigError, match="update"):
        MLPParams(update="sometimes")

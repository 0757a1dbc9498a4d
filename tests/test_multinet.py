"""The multinet brain's pieces against their maps and hand-computed updates."""

from __future__ import annotations

import numpy as np
import pytest

from evobrains.brains import multinet as M


def test_single_neuron_lyapunov_chaotic_and_periodic():
    # Aihara's map y <- 0.7 y - f(y) + a, eps = 0.02: chaotic at a = 0.35, period 2 at a = 0.5
    assert M.neuron_map_lyapunov(0.7, 1.0, 0.02, 0.35, 20000, 1000) > 0.2
    assert M.neuron_map_lyapunov(0.7, 1.0, 0.02, 0.5, 20000, 1000) < -0.2


def _one_neuron(k, theta):
    rowptr, col = np.array([0, 0]), np.zeros(0, dtype=np.int64)
    scal = np.zeros(len(M.SCALARS))
    scal[[M.S_K, M.S_ALPHA, M.S_THETA, M.S_EPS]] = k, 1.0, theta, 0.02
    return rowptr, col, scal


def test_network_neuron_is_aihara_map():
    k, a = 0.7, 0.35
    theta = -a / (1 - k)  # a = -theta (1 - k)
    rowptr, col, _ = _one_neuron(k, theta)
    xi, eta, zeta, x, tmp = (np.zeros(1) for _ in range(5))
    y, f = -theta, lambda y: 1.0 / (1.0 + np.exp(-y / 0.02))
    for _ in range(12):  # chaos: compare a short stretch only
        M.rnn_update(
            np.zeros(1), rowptr, col, np.zeros(0), xi, eta, zeta, x, tmp, k, 1.0, theta, 0.02
        )
        assert x[0] == pytest.approx(f(y), abs=1e-9)
        y = k * y - f(y) + a


@pytest.mark.parametrize(("a", "sign"), [(0.35, 1), (0.5, -1)])
def test_network_lyapunov_of_one_neuron_matches_map(a, sign):
    k = 0.7
    rowptr, col, scal = _one_neuron(k, -a / (1 - k))
    lam = M.network_lyapunov(
        np.zeros(1), np.zeros((1, 1)), rowptr, col, np.zeros(0), scal, 4000, 500, 1e-8
    )
    ref = M.neuron_map_lyapunov(k, 1.0, 0.02, a, 4000, 500)
    assert np.sign(lam) == sign
    assert lam == pytest.approx(ref, abs=0.08)


def test_hebbian_update_by_hand():
    rowptr = np.array([0, 1, 2])
    col = np.array([1, 0])  # edge 0: 1 -> 0 (excitatory), edge 1: 0 -> 1 (inhibitory)
    sign = np.array([1.0, -1.0])
    mag = np.array([0.5, 0.2])
    w = sign * mag
    M.hebbian_update(rowptr, col, sign, mag, w, np.array([0.8, 0.5]), 0.1, 0.01)
    # 0.5 + 0.1 (1 - 0.5) 0.8*0.5 - 0.01*0.5 ; 0.2 + 0.1 (1 - 0.2) 0.5*0.8 - 0.01*0.2
    np.testing.assert_allclose(mag, [0.515, 0.23], rtol=1e-14)
    np.testing.assert_allclose(w, [0.515, -0.23], rtol=1e-14)


def test_som_winner_and_update_by_hand():
    som = np.array([[0.0, 0.0], [1.0, 0.0]])
    x = np.array([0.6, 0.2])
    c, d2 = M.som_winner(som, x)
    assert (c, d2) == (1, pytest.approx(0.2))
    hmat = np.array([[1.0, 0.5], [0.5, 1.0]])
    M.som_update(som, x, c, hmat, 0.5)
    np.testing.assert_allclose(som, [[0.15, 0.05], [0.8, 0.1]], rtol=1e-14)


def test_cognitron_update_by_hand():
    u = np.full((1, 9), 0.4)
    M.cognitron_update(u, 0, 3, 0.5, 0.6, 0.5)  # 0.4 + 0.5*0.5*0.6*(1 - 0.4)
    assert u[0, 3] == pytest.approx(0.49)
    M.cognitron_update(u, 0, 2, 0.5, -0.6, 0.5)  # 0.4 + 0.5*0.5*(-0.6)*0.4
    assert u[0, 2] == pytest.approx(0.34)
    assert u[0, 0] == 0.4


def test_think_settles_and_records():
    p = M.MultinetParams(max_iterations=40, settle_iterations=4)
    topo = M.build_topology(p, 24)
    layout = M.multinet_layout(p)
    g = layout.random(np.random.default_rng(1), 1)
    g[0, layout.slice("eps")] = 0.1  # shallow and weakly coupled: a stable fixed point
    g[0, layout.slice("w_exc")] = 0.05
    g[0, layout.slice("som_rate")] = 0.3
    scal, _ = M.decode_genomes(g, p, layout)
    n, E = p.n_neurons, topo.col.size
    mag = topo.mag.copy()
    w = topo.sign * mag
    st = [np.zeros(n) for _ in range(6)]
    rec = np.zeros(40, dtype=np.int64)
    som = topo.som0.copy()
    c, act, it, ok = M.think(
        np.full(24, 0.5),
        topo.v,
        topo.rowptr,
        topo.col,
        topo.sign,
        mag,
        w,
        *st,
        som,
        topo.hmat,
        scal[0],
        40,
        4,
        np.zeros(4, dtype=np.int64),
        np.zeros(4),
        rec,
        True,
    )
    assert ok and it < 40 and 0 < act <= 1
    assert np.all(rec[it - 4 : it] == c) and np.all(rec[it:] == -1)
    assert E > 0 and not np.array_equal(mag, topo.mag)  # eq. 3 learned


def test_layout_and_topology():
    p = M.MultinetParams()
    layout = M.multinet_layout(p)
    assert layout.size == len(M.SCALARS) + 25 * 9
    assert M.multinet_layout(p.replace(evolve_output_weights=False)).size == len(M.SCALARS)
    topo = M.build_topology(p, 24)
    assert topo.rowptr[-1] == topo.col.size and p.n_neurons == 84
    # neighbourhood bias: near pairs are connected far more often than distant ones
    post = np.repeat(np.arange(84), np.diff(topo.rowptr))
    d = np.array([M.cylinder_distance(i, j, 12) for i, j in zip(post, topo.col)])
    assert np.mean(d <= 2) > 0.5 and d.min() >= 1
    assert np.all(topo.sign[topo.inhibitory[topo.col]] < 0)
    with pytest.raises(ValueError, match="settle_iterations"):
        M.MultinetParams(max_iterations=3, settle_iterations=5)

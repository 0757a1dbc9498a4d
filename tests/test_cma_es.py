"""CMA-ES alone (the update CMA-ME's emitters share): hand cases, it solves what it should,
it learns a covariance, it is deterministic and stays in the box."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from evobrains.evolution.cma_es import CmaEs, CmaState, cma_update


def _run(f, start, low, high, *, iterations, sigma0=0.3, population=12, seed=0):
    es = CmaEs(start, low, high, sigma0=sigma0, population=population,
               rng=np.random.default_rng(seed))  # fmt: skip
    for _ in range(iterations):
        x = es.ask()
        assert np.all(x >= low) and np.all(x <= high)
        es.tell(x, f(x))
    return es


def test_one_parent_moves_the_mean_onto_the_best_child():
    # lambda 2 or 3: mu = 1, weight 1, so the new mean is the best child exactly
    s = CmaState(np.array([0.5, 0.5]), 0.1, np.eye(2), np.zeros(2), np.zeros(2), 0)
    ranked = np.array([[0.6, 0.45], [0.3, 0.9], [0.5, 0.1]])
    for lam in (2, 3):
        assert np.allclose(cma_update(s, ranked[:lam]).mean, ranked[0])
    out = cma_update(s, ranked)
    assert out.updates == 1 and np.allclose(out.cov, out.cov.T)
    assert np.all(np.linalg.eigvalsh(out.cov) > 0)


def test_the_step_shrinks_near_the_optimum_and_never_passes_the_box():
    s = CmaState(np.full(3, 0.5), 0.9, np.eye(3), np.zeros(3), np.zeros(3), 0)
    far = np.full((6, 3), 0.5) + np.linspace(0.4, 0.9, 6)[:, None]  # a long straight step
    assert cma_update(s, far).sigma <= 1.0
    near = 0.5 + 1e-4 * np.random.default_rng(1).standard_normal((6, 3))
    assert cma_update(s, near).sigma < s.sigma


def test_it_solves_a_shifted_sphere():
    low, high = np.full(8, -5.0), np.full(8, 5.0)
    es = _run(lambda x: -np.sum((x - 1.0) ** 2, axis=1), np.full(8, 3.0), low, high,
              iterations=250)  # fmt: skip
    assert es.best_fitness > -1e-8 and np.allclose(es.best, 1.0, atol=1e-4)


def test_it_learns_the_shape_of_an_ill_conditioned_valley():
    # f = -(x0'^2 + 1e4 x1'^2) in axes turned 30 deg: the covariance's long axis must lie
    # along the valley (x0'), its eigenvalues about 1e4 apart
    t = np.deg2rad(30)
    R = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])

    def f(x):
        y = (x - 0.2) @ R
        return -(y[:, 0] ** 2 + 1e4 * y[:, 1] ** 2)

    es = _run(f, np.array([2.0, -1.0]), np.full(2, -5.0), np.full(2, 5.0), iterations=120)
    vals, vecs = np.linalg.eigh(es.s.cov)
    assert 1e2 < vals[1] / vals[0] < 1e6
    assert abs(vecs[:, 1] @ R[:, 0]) > 0.99
    assert es.best_fitness > -1e-6


def test_same_generator_same_search():
    f = lambda x: -np.sum(np.abs(x), axis=1)  # noqa: E731
    a, b = (_run(f, np.ones(4), -np.ones(4) * 2, np.ones(4) * 2, iterations=30, seed=7)
            for _ in range(2))  # fmt: skip
    assert np.array_equal(a.best, b.best)
    for k, v in a.state().items():
        assert np.array_equal(v, b.state()[k]), k


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="high > low"):
        CmaEs(np.zeros(2), np.zeros(2), np.array([1.0, 0.0]), sigma0=0.1, population=4,
              rng=np.random.default_rng(0))  # fmt: skip
    with pytest.raises(ValueError, match="population is 1"):
        CmaEs(np.zeros(2), -np.ones(2), np.ones(2), sigma0=0.1, population=1,
              rng=np.random.default_rng(0))  # fmt: skip


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 6), lam=st.integers(2, 12), seed=st.integers(0, 10**6),
       sigma=st.floats(0.01, 1.0), updates=st.integers(0, 50))  # fmt: skip
def test_an_update_keeps_a_covariance_and_moves_the_mean_to_the_weighted_top_half(
    n, lam, seed, sigma, updates
):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, n))
    s = CmaState(rng.uniform(0, 1, n), sigma, a @ a.T + 0.1 * np.eye(n),
                 rng.standard_normal(n) * 0.1, rng.standard_normal(n) * 0.1, updates)  # fmt: skip
    ranked = rng.uniform(0, 1, (lam, n))
    out = cma_update(s, ranked)
    mu = lam // 2
    w = np.log(mu + 0.5) - np.log(np.arange(1, mu + 1))  # Hansen's log weights, by hand
    assert np.allclose(out.mean, (w / w.sum()) @ ranked[:mu])
    assert np.array_equal(out.cov, out.cov.T) and np.linalg.eigvalsh(out.cov).min() > 0
    assert 0 < out.sigma <= 1.0 and out.updates == updates + 1

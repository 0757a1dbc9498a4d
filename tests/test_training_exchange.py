"""Training episodes with food and water exchanged (``[training] exchange``): which episodes
(a hash of the seed, checked against a readable splitmix64), what an exchanged episode is (the
run's layout with the two landmarks' places exchanged in every phase, through the same
kernel), and that the test world never sees it."""

import numpy as np
import pytest

from conftest import certificate_and_random
from evobrains.config import load_config
from evobrains.experiments.capi_doya_2005.certificates import lrnn_certificate
from evobrains.params import ConfigError
from evobrains.tasks import build_problem
from evobrains.worlds.foraging import FOOD, NEST, WATER
from evobrains.worlds.foraging.training import exchange_food_water, exchanged_episodes

EXCHANGE_TAG = int.from_bytes(b"exchange", "big")


def test_the_exchanged_episodes_are_a_hash_of_the_seed(splitmix_unit):
    rng = np.random.default_rng(5)
    seeds = rng.integers(0, 2**63, size=400, dtype=np.uint64) * np.uint64(2) + np.uint64(1)
    got = exchanged_episodes(seeds, 0.3)
    want = np.array([splitmix_unit(int(s), EXCHANGE_TAG) < 0.3 for s in seeds])
    assert np.array_equal(got, want)
    assert not exchanged_episodes(seeds, 0.0).any()
    assert exchanged_episodes(seeds, 1.0).all()
    # small consecutive seeds (as tests and users pass them) are spread as well
    share = exchanged_episodes(np.arange(20_000, dtype=np.uint64), 0.5).mean()
    assert abs(share - 0.5) < 4 * np.sqrt(0.25 / 20_000)


def test_exchange_swaps_food_and_water_in_every_phase():
    lm = np.arange(18, dtype=float).reshape(3, 3, 2)
    ex = exchange_food_water(lm)
    assert np.array_equal(ex[:, FOOD], lm[:, WATER])
    assert np.array_equal(ex[:, WATER], lm[:, FOOD])
    assert np.array_equal(ex[:, NEST], lm[:, NEST])


def _problems(share, *extra):
    over = ["world.lifetime=300", *extra]
    cfg = load_config("foraging-lrnn-changing", [*over, f"training.exchange={share}"], seed=2)
    train = build_problem(cfg.problem_spec(training=True))
    plain = build_problem(load_config("foraging-lrnn-changing", over, seed=2).problem_spec())
    return train, plain


@pytest.mark.parametrize("extra", [(), ("world.environment=fixed",)])
def test_an_exchanged_episode_is_the_layout_with_food_and_water_exchanged(extra):
    train, plain = _problems(0.5, *extra)
    rng = np.random.default_rng(0)
    g = certificate_and_random(train.layout, rng, 6)
    seeds = rng.integers(0, 2**63, size=(6, 4), dtype=np.uint64)
    fit, counts = train.evaluate_visits(g, seeds)
    f0, c0 = plain.evaluate_visits(g, seeds)
    plain.landmarks = exchange_food_water(plain.landmarks)
    f1, c1 = plain.evaluate_visits(g, seeds)
    ex = exchanged_episodes(seeds, 0.5)
    assert ex.any() and (~ex).any()
    assert np.array_equal(fit, np.where(ex, f1, f0))
    assert np.array_equal(counts, np.where(ex[..., None], c1, c0))
    assert np.array_equal(train.evaluate(g, seeds), fit)
    assert not np.array_equal(f0, f1)  # the exchange changes episodes


def test_the_certificate_goes_by_colour_so_the_exchange_keeps_its_score():
    """The hand-built LRNN picks food or water by its colour: exchanging their places costs it
    little, where a controller that goes by the layout would lose its in-order visits."""
    train, plain = _problems(1.0)
    seeds = np.arange(30, dtype=np.uint64)[None, :]
    cert = lrnn_certificate()[None, :]
    ex, _ = train.evaluate_visits(cert, seeds)
    own, _ = plain.evaluate_visits(cert, seeds)
    assert ex.mean() > 12.0 and own.mean() > 12.0
    assert abs(ex.mean() - own.mean()) < 3.0


def test_the_test_world_and_a_zero_share_are_the_plain_world():
    cfg = load_config("foraging-lrnn-changing", ["world.lifetime=300", "training.exchange=1"])
    assert build_problem(cfg.problem_spec()).exchange == 0.0  # never the test world
    assert build_problem(cfg.problem_spec(training=True)).exchange == 1.0
    train, plain = _problems(0.0)
    rng = np.random.default_rng(1)
    g = rng.uniform(train.layout.low, train.layout.high, size=(3, train.layout.size))
    s = rng.integers(0, 2**63, size=(3, 2), dtype=np.uint64)
    assert np.array_equal(train.evaluate_descriptors(g, s)[1], plain.evaluate_descriptors(g, s)[1])


def test_bad_shares_are_refused_with_the_field():
    with pytest.raises(ConfigError, match=r"training.exchange: got 1.5; allowed: .*\[0, 1\]"):
        load_config("foraging-lrnn-changing", ["training.exchange=1.5"])
    # a late start is allowed with the exchange alone
    late = ["generations=6", "training.exchange=0.5", "training.from_generation=3"]
    cfg = load_config("foraging-lrnn-changing-strong", late)
    assert build_problem(cfg.problem_spec(training=True, generation=2)).exchange == 0.0
    assert build_problem(cfg.problem_spec(training=True, generation=3)).exchange == 0.5

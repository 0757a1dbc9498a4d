"""A share of training episodes with the training world's swaps (``[training] swap_share``):
which episodes (a hash of the seed with its own tag, checked against a readable splitmix64),
what each kind of episode is (the training world's or the test world's rollout, through the
same kernel), with and without exchanged episodes, and the errors that name the field."""

import numpy as np
import pytest

from conftest import certificate_and_random
from evobrains.config import load_config
from evobrains.params import ConfigError
from evobrains.tasks import build_problem
from evobrains.worlds.foraging.training import (
    exchange_food_water,
    exchanged_episodes,
    swap_world_episodes,
)

SWAP_TAG = int.from_bytes(b"swapshar", "big")


def test_the_swap_episodes_are_a_hash_of_the_seed_independent_of_the_exchange(splitmix_unit):
    rng = np.random.default_rng(7)
    seeds = rng.integers(0, 2**63, size=400, dtype=np.uint64)
    got = swap_world_episodes(seeds, 0.4)
    assert np.array_equal(got, np.array([splitmix_unit(int(s), SWAP_TAG) < 0.4 for s in seeds]))
    assert swap_world_episodes(seeds, 1.0).all()
    many = np.arange(40_000, dtype=np.uint64)
    sw, ex = swap_world_episodes(many, 0.5), exchanged_episodes(many, 0.5)
    sd = np.sqrt(0.25 / many.size)
    assert abs(sw.mean() - 0.5) < 4 * sd
    # another tag: the two choices are (close to) independent, not the same episodes
    assert abs((sw & ex).mean() - 0.25) < 4 * np.sqrt(0.25 * 0.75 / many.size)


def _worlds(share, exchange=0.0):
    over = ["world.lifetime=300", "training.swaps=5"]
    mixed = load_config(
        "foraging-lrnn-changing",
        [*over, f"training.swap_share={share}", f"training.exchange={exchange}"],
        seed=3,
    )
    swaps = load_config("foraging-lrnn-changing", over, seed=3)
    test = load_config("foraging-lrnn-changing", ["world.lifetime=300"], seed=3)
    return (
        build_problem(mixed.problem_spec(training=True)),
        build_problem(swaps.problem_spec(training=True)),
        build_problem(test.problem_spec()),
    )


@pytest.mark.parametrize("exchange", [0.0, 0.5])
def test_each_episode_is_the_swap_world_or_the_test_world(exchange):
    mixed, swaps, test = _worlds(0.5, exchange)
    rng = np.random.default_rng(2)
    g = certificate_and_random(mixed.layout, rng, 6)
    seeds = rng.integers(0, 2**63, size=(6, 6), dtype=np.uint64)
    fit, counts = mixed.evaluate_visits(g, seeds)
    f_sw, c_sw = swaps.evaluate_visits(g, seeds)
    f_te, c_te = test.evaluate_visits(g, seeds)
    sw = swap_world_episodes(seeds, 0.5)
    assert sw.any() and (~sw).any()
    if exchange:  # the exchanged episodes of both worlds, by the exchange's own hash
        ex = exchanged_episodes(seeds, exchange)
        assert (ex & sw).any() and (ex & ~sw).any()
        swaps.landmarks = test.landmarks = exchange_food_water(test.landmarks)
        fx_sw, cx_sw = swaps.evaluate_visits(g, seeds)
        fx_te, cx_te = test.evaluate_visits(g, seeds)
        f_sw, f_te = np.where(ex, fx_sw, f_sw), np.where(ex, fx_te, f_te)
        c_sw = np.where(ex[..., None], cx_sw, c_sw)
        c_te = np.where(ex[..., None], cx_te, c_te)
    assert np.array_equal(fit, np.where(sw, f_sw, f_te))
    assert np.array_equal(counts, np.where(sw[..., None], c_sw, c_te))
    assert np.array_equal(mixed.evaluate(g, seeds), fit)
    assert not np.array_equal(f_sw, f_te)  # the two worlds differ on these episodes


def test_a_share_of_one_is_the_swap_world_and_the_test_world_never_sees_it():
    full, swaps, _ = _worlds(1.0)
    rng = np.random.default_rng(4)
    g = rng.uniform(full.layout.low, full.layout.high, size=(4, full.layout.size))
    s = rng.integers(0, 2**63, size=(4, 3), dtype=np.uint64)
    assert np.array_equal(full.evaluate_descriptors(g, s)[1], swaps.evaluate_descriptors(g, s)[1])
    cfg = load_config("foraging-lrnn-changing", ["training.swaps=3", "training.swap_share=0.25"])
    assert build_problem(cfg.problem_spec()).swap_share == 1.0  # the test world: no swaps
    assert build_problem(cfg.problem_spec(training=True)).swap_share == 0.25


def test_bad_swap_shares_are_refused_with_the_field():
    with pytest.raises(ConfigError, match=r"training.swap_share: got 0; allowed: .*\(0, 1\]"):
        load_config("foraging-lrnn-changing", ["training.swaps=3", "training.swap_share=0"])
    with pytest.raises(ConfigError, match=r"training.swap_share: got 0.5; allowed: 1 unless"):
        load_config("foraging-lrnn-changing", ["training.swap_share=0.5"])

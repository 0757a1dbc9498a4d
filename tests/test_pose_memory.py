"""The memoryless rules behind the FFNN certificate: each rule by hand, the mirror image
exact, the stored genome an imitation of the rules, and the rules following the sequence."""

import numpy as np
import pytest

from evobrains.experiments.capi_doya_2005 import pose_memory as pm
from evobrains.experiments.capi_doya_2005.certificates import FFNN_W_HO, FFNN_W_IH


def x(angle=0.0, colour=None, touch=None):
    v = np.zeros(7)
    v[0] = angle
    if colour:
        v[{"R": 1, "G": 2, "B": 3}[colour]] = 1.0
    if touch:
        v[{"food": 4, "water": 5, "nest": 6}[touch]] = 1.0
    return v


@pytest.mark.parametrize(
    "obs, wheels",
    [
        (x(), (0.6, 1.0)),  # nothing in view: arc left
        (x(0.5, "R"), (1.0, 1.0)),  # food dead ahead
        (x(0.7, "B"), (0.1, 1.0)),  # water 18 deg left: turn 0.9 left
        (x(0.3, "R"), (1.0, 0.1)),  # food 18 deg right
        (x(0.5 + 20 / 90, "G"), (1.0, 1.0)),  # the nest held at 20 deg left: straight on
        (x(0.9, "G"), (0.2, 1.0)),  # 36 deg left: 16 deg past the hold, turn left
        (x(0.4, "G"), (0.45, 1.0)),  # 9 deg right: push it out to 20 deg right
        (x(0.5, "R", "food"), (0.0, 1.0)),  # on the food: pivot left, whatever is seen
        (x(0.5, "B", "water"), (1.0, 0.0)),  # on the water: pivot right
        (x(0.3, "G", "food"), (0.9, 1.0)),  # the nest seen from the food: held, 18 deg right
        (x(0.6, "G", "nest"), (1.0, 0.0)),  # on the nest, the nest in view: pivot right
        (x(0.0, None, "nest"), (0.0, 1.0)),  # on the nest, nothing in view: pivot left
        (x(0.6, "B", "nest"), (0.55, 1.0)),  # on the nest, the water in view: steer to it
    ],
)
def test_each_rule_by_hand(obs, wheels):
    assert np.allclose(pm.pose_policy(obs[None]), [wheels])


@pytest.mark.parametrize(
    "obs, wheels",
    [
        (x(), (1.0, 0.6)),  # nothing in view: arc right
        (x(0.7, "B"), (0.1, 1.0)),  # steering to a target is the same either way
        (x(0.5, "R", "food"), (1.0, 0.0)),  # on the food: pivot right
        (x(0.5, "B", "water"), (0.0, 1.0)),  # on the water: pivot left
        (x(0.4, "G", "nest"), (0.0, 1.0)),  # on the nest, the nest in view: pivot left
        (x(1.0, "G"), (0.0, 1.0)),  # the nest at the left edge: 25 past the hold, turn 1
        (x(0.0, "G"), (1.0, 0.0)),  # at the right edge (angle 0 with a colour: in view)
        (x(0.5 - 20 / 90, "G"), (1.0, 1.0)),  # held 20 deg right: straight on
    ],
)
def test_each_rule_by_hand_in_the_other_handedness(obs, wheels):
    assert np.allclose(pm.pose_policy(obs[None], 1), [wheels])


def test_the_other_handedness_is_the_mirror_image():
    rng = np.random.default_rng(3)
    obs = np.zeros((400, 7))
    obs[:, 0] = rng.random(400)
    seen = rng.integers(0, 4, 400)  # 0: nothing in view
    obs[seen > 0, seen[seen > 0]] = 1.0
    obs[seen == 0, 0] = 0.0
    obs[:, 4:] = rng.random((400, 3)) < 0.2
    assert np.array_equal(pm.pose_policy(obs, 1), pm.pose_policy(pm.mirror_inputs(obs))[:, ::-1])
    w_ih, w_ho = rng.uniform(-3, 3, (7, 5)), rng.uniform(-10, 10, (5, 2))
    m_ih, m_ho = pm.mirror_weights(w_ih, w_ho)
    assert np.allclose(pm.act(m_ih, m_ho, obs), pm.act(w_ih, w_ho, pm.mirror_inputs(obs))[:, ::-1],
                       rtol=0, atol=1e-12)  # fmt: skip
    m_ih, _ = pm.mirror_weights(FFNN_W_IH, FFNN_W_HO)
    assert np.abs(m_ih).max() <= 10.0  # the mirrored certificate is inside the bounds too


def test_handedness_by_hand():
    food_north_water_east = np.array([[0.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
    assert pm.handedness(food_north_water_east) == -1  # north to east: clockwise
    assert pm.handedness(food_north_water_east[[1, 0, 2]]) == 1


def test_the_rules_follow_the_sequence_and_the_stored_genome_imitates_them():
    pytest.importorskip("gymnasium")
    from evobrains.interop import ForagingVectorEnv
    from evobrains.seeding import tuning_seeds

    env = ForagingVectorEnv(4, run_seed=0, environment="fixed")  # layout 0: handedness -1
    obs, _ = env.reset(seed=[int(s) for s in tuning_seeds(0, 4)])
    total, states = np.zeros(4), []
    for _ in range(env.consts.steps):
        states.append(obs.copy())
        obs, reward, *_ = env.step(pm.pose_policy(obs))
        total += reward
    assert total.mean() >= 15.0, total  # measured 20.5
    s = np.concatenate(states)
    err = np.abs(pm.act(FFNN_W_IH, FFNN_W_HO, s) - pm.pose_policy(s)).mean()
    assert err < 0.05, err  # the network does what the rules say on the rules' own states


def test_distil_fits_the_rules():
    w0 = pm.distil(0, rounds=0, episodes=1, iterations=0)  # the initial weights
    w = pm.distil(0, rounds=1, episodes=1, iterations=150)
    assert w[0].shape == (7, 5) and w[1].shape == (5, 2)
    assert np.abs(w[0]).max() <= 10 and np.abs(w[1]).max() <= 10
    s = pm._visited(0, np.array([12345], dtype=np.uint64), pm.pose_policy)
    errs = [np.mean((pm.act(*v, s) - pm.pose_policy(s)) ** 2) for v in (w0, w)]
    assert errs[1] < 0.5 * errs[0], errs


@pytest.mark.slow
def test_the_stored_genome_is_distil_of_layout_0():
    # about 1 min: the documented call gives the stored weights (to 0.011 on the machine that
    # made them; BLAS summation order elsewhere may move a last digit, so the behaviour is
    # what must hold: the same score on layout 0's test episodes, within 0.5)
    from evobrains.experiments.capi_doya_2005.certificates import ffnn_certificate
    from evobrains.interop import problem_for
    from evobrains.seeding import held_out_seeds

    w_ih, w_ho = pm.distil(0)
    assert np.abs(w_ih - FFNN_W_IH).max() < 0.5 and np.abs(w_ho - FFNN_W_HO).max() < 0.5
    pr = problem_for("foraging-ffnn-fixed", seed=0)
    ts = held_out_seeds(0, 20)[:, None]
    fresh = ffnn_certificate(-1).copy()
    fresh[:35], fresh[35:45] = w_ih.ravel(), w_ho.ravel()
    scores = [pr.evaluate(np.repeat(g[None], 20, axis=0), ts).mean()
              for g in (fresh, ffnn_certificate(-1))]  # fmt: skip
    assert abs(scores[0] - scores[1]) <= 0.5, scores

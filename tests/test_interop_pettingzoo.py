"""PettingZoo interop: the parallel API test, and env episodes equal native team rollouts."""

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from pettingzoo.test import parallel_api_test  # noqa: E402

from evobrains.brains.multinet import MultinetParams  # noqa: E402
from evobrains.interop import TransportEnv  # noqa: E402
from evobrains.params import ConfigError  # noqa: E402
from evobrains.worlds.transport import TransportParams, TransportProblem  # noqa: E402

SMALL_BRAIN = MultinetParams(rings=3, per_ring=8, som_rows=3, som_cols=3, max_iterations=10)
WORLDS = {
    "paper": {"steps": 30},
    "carry": {"steps": 30, "carry": True, "height": 26, "n_robots": 6},
}


def test_parallel_api():
    env = TransportEnv(render_mode="rgb_array", steps=40)
    parallel_api_test(env, num_cycles=100)
    assert env.possible_agents == [f"robot_{r}" for r in range(4)]
    assert env.observation_space("robot_0") is env.observation_space("robot_0")


@pytest.mark.parametrize("world", list(WORLDS))
def test_replayed_moves_match_the_native_rollout(world):
    """The native team's moves, stepped through the env: same cells, table, penalties, and
    each agent's return is its native F; the team's mean is the native fitness."""
    params = WORLDS[world]
    pr = TransportProblem(TransportParams(**params), SMALL_BRAIN)
    env = TransportEnv(**params)
    g = pr.layout.random(np.random.default_rng(3), 3)
    for row, seed in enumerate((5, 6, 2**63 + 11)):
        tr = pr.trace(g[row], seed)
        obs, _ = env.reset(seed=seed)
        assert np.array_equal(env.state_arrays["positions"], tr["positions"][0])
        assert np.array_equal(env.state_arrays["obstacles"], tr["obstacles"])
        ret = dict.fromkeys(env.agents, 0.0)
        for t in range(params["steps"]):
            acts = {a: int(tr["moves"][t, r]) for r, a in enumerate(env.agents)}
            obs, rew, term, trunc, info = env.step(acts)
            st = env.state_arrays
            assert np.array_equal(st["positions"], tr["positions"][t + 1]), t
            assert np.array_equal(st["table"], tr["table"][t + 1]), t
            for r, a in enumerate(env.possible_agents):
                pen = [info[a]["collision"], info[a]["away"], info[a]["out_of_sight"]]
                assert pen == tr["penalties"][t, r].tolist(), (t, a)
                ret[a] += rew[a]
        assert env.agents == [] and all(trunc.values()) and not any(term.values())
        fit = np.array([info[a]["fitness"] for a in env.possible_agents])
        np.testing.assert_array_equal(fit, tr["robot_fitness"])
        np.testing.assert_allclose(list(ret.values()), tr["robot_fitness"], rtol=0, atol=1e-9)
        assert fit.mean() == pytest.approx(tr["stats"]["fitness"], abs=1e-12)
        assert tr["stats"]["collisions"] + tr["stats"]["steps_moved"] > 0


def test_observations_are_the_native_detectors():
    env = TransportEnv(steps=5, sight_range=16)
    obs, _ = env.reset(seed=1)
    assert set(obs) == set(env.agents)
    for a, o in obs.items():
        assert o.shape == (24,) and o in env.observation_space(a)
    assert max(o[:8].max() for o in obs.values()) > 0  # someone sees the table
    # the paper preset's sight (10) is below the 13-14 rows to the table: nobody does
    obs, _ = TransportEnv(steps=5).reset(seed=1)
    assert max(o[:8].max() for o in obs.values()) == 0


def test_seeds_render_and_errors():
    env = TransportEnv(render_mode="rgb_array", steps=3)
    a, _ = env.reset(seed=9)
    env.reset()
    b, _ = env.reset(seed=9)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (24 * 12, 24 * 12, 3)
    with pytest.raises(ValueError, match="0..8"):
        env.step({"robot_0": 9})
    with pytest.raises(ConfigError, match="n_robot: unknown key.*n_robots"):
        TransportEnv(n_robot=3)

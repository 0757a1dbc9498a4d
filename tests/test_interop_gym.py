"""Gymnasium interop: the env API checks, and env episodes equal native rollouts bit for bit."""

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from gymnasium.vector import AutoresetMode  # noqa: E402

import evobrains.interop as interop  # noqa: E402
from evobrains import seeding  # noqa: E402
from evobrains.brains import PACKED_BRAINS, BrainParams  # noqa: E402
from evobrains.interop import BrainPolicy, ForagingEnv, ForagingVectorEnv  # noqa: E402
from evobrains.params import ConfigError  # noqa: E402
from evobrains.worlds.foraging import ForagingParams, ForagingProblem  # noqa: E402

SHORT = {"lifetime": 10.0, "environment": "changing"}  # T = 200 steps, layout changes twice


def _problem(brain="lrnn", run_seed=0, **world):
    return ForagingProblem(ForagingParams(**{**SHORT, **world}), BrainParams(name=brain), run_seed)


def _run(env, policy, seed):
    """(observations (T+1, n_in), rewards (T,)) of one episode."""
    obs, _ = env.reset(seed=seed)
    xs, rs, done = [obs], [], False
    while not done:
        obs, r, term, trunc, _ = env.step(policy(obs))
        xs.append(obs)
        rs.append(r)
        done = term or trunc
    return np.array(xs), np.array(rs)


@pytest.mark.filterwarnings("ignore:.*not having a spec")
@pytest.mark.parametrize("world", [SHORT, {**SHORT, "tactile_units": 2, "nest_reward": False}])
def test_check_env(world):
    env = ForagingEnv(render_mode="rgb_array", **world)
    check_env(env, skip_render_check=False)
    assert env.observation_space.shape == (4 + env.world.tactile_units,)
    made = gym.make(interop.FORAGING_ID, **world)
    check_env(made.unwrapped)  # with a spec: also every declared render mode via spec.make
    assert isinstance(made.unwrapped, ForagingEnv)


def test_keywords_are_params_and_misspelt_ones_fail():
    env = ForagingEnv(lifetime=5.0, view_angle=60.0, tactile_units=2)
    assert env.consts.steps == 100 and env.observation_space.shape == (6,)
    with pytest.raises(ConfigError, match="lifetme: unknown key.*lifetime"):
        ForagingEnv(lifetme=5.0)
    with pytest.raises(ConfigError, match="view_angle"):
        gym.make(interop.FORAGING_ID, view_angle=500.0)


def test_scripted_policy_matches_native_rollout():
    """reset(seed=s) is the native episode seed s: per-step inputs and rewards agree."""
    pr = _problem()
    env = ForagingEnv(**SHORT)
    seeds = [0, 1, 2, 2**64 - 1]
    tb = pr.trace_batch(None, seeds, policy="scripted")
    for r, s in enumerate(seeds):
        xs, rs = _run(env, lambda obs: env.scripted_action(), s)
        np.testing.assert_array_equal(xs[:-1], tb["inputs"][r])
        np.testing.assert_array_equal(rs, tb["reward"][r])
        assert rs.sum() == pr.evaluate_policy("scripted", [s])[0]
    assert tb["fitness"].max() > 0  # the check would be weak without visits


def test_random_actions_match_native_replay():
    long = {**SHORT, "lifetime": 50.0}  # T = 1000: time for random wheels to find landmarks
    pr = _problem(run_seed=4, **long)
    env = ForagingEnv(run_seed=4, **long)
    env.action_space.seed(7)
    T = pr.consts.steps
    acts = np.array([env.action_space.sample() for _ in range(T)])
    acts[::3] = 1.0  # full speed now and then, so the robot crosses the arena
    acts[1::11] *= 1.5  # out of the box: clipped by both
    pool = np.arange(200)  # the episodes (seeds) where these actions reach landmarks
    tb = pr.trace_batch(None, pool, policy="replay", actions=np.repeat(acts[None], 200, axis=0))
    visits = (tb["visit"] >= 0).sum(axis=1)
    hit = np.flatnonzero(visits)
    assert hit.size >= 2  # the check would be weak without visits (rewards)
    for r in (*hit[:2], 0):
        replay = iter(acts)
        xs, rs = _run(env, lambda obs, replay=replay: next(replay), int(pool[r]))
        np.testing.assert_array_equal(xs[:-1], tb["inputs"][r])
        np.testing.assert_array_equal(rs, tb["reward"][r])
        assert rs.sum() == tb["fitness"][r]


@pytest.mark.parametrize("brain", PACKED_BRAINS)
def test_evolved_brain_through_the_vector_env_earns_its_fitness(brain):
    """n genomes' brains step n envs at once; each return equals evaluate() bit for bit."""
    pr = _problem(brain)
    g = pr.layout.random(np.random.default_rng(5), 200)
    seeds = seeding.episode_seeds(1, 0, np.arange(200), 1)
    fit = pr.evaluate(g, seeds)[:, 0]
    rows = np.argsort(-np.abs(fit), kind="stable")[:6]  # genomes whose episodes score
    assert np.abs(fit[rows]).min() > 0
    venv = ForagingVectorEnv(len(rows), **SHORT)
    policy = BrainPolicy(pr, g[rows])
    obs, _ = venv.reset(seed=[int(s) for s in seeds[rows, 0]])
    ret, done = np.zeros(len(rows)), False
    while not done:
        obs, r, term, trunc, _ = venv.step(policy(obs))
        ret += r
        done = trunc.all()
    np.testing.assert_array_equal(ret, fit[rows])


def test_vector_env_autoreset_next_step_and_seeds():
    world = {"lifetime": 0.5, "environment": "changing"}  # T = 10
    venv = gym.make_vec(interop.FORAGING_ID, num_envs=3, **world)
    assert isinstance(venv, ForagingVectorEnv)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert venv.observation_space.shape == (3, 7) and venv.action_space.shape == (3, 2)
    singles = [ForagingEnv(**world) for _ in range(3)]
    obs, info = venv.reset(seed=100)
    np.testing.assert_array_equal(info["episode_seed"], [100, 101, 102])
    sobs = [e.reset(seed=100 + i)[0] for i, e in enumerate(singles)]
    rng = np.random.default_rng(0)
    for step in range(25):  # two episodes and a half
        a = rng.uniform(0, 1, (3, 2))
        obs, r, term, trunc, info = venv.step(a)
        assert not term.any()
        assert trunc.all() == (step in (9, 20)) and trunc.any() == trunc.all()
        if step in (10, 21):  # the autoreset step: first observation, reward 0
            assert (r == 0).all() and (info["step"] == 0).all()
            sobs = [e.reset()[0] for e in singles]  # the next seed from each env's generator
            np.testing.assert_array_equal(obs, np.array(sobs))
            np.testing.assert_array_equal(info["episode_seed"], [e.episode_seed for e in singles])
            continue
        for i, e in enumerate(singles):
            so, sr, _, st, _ = e.step(a[i])
            np.testing.assert_array_equal(obs[i], so)
            assert r[i] == sr and trunc[i] == st
    assert obs in venv.observation_space
    venv.close()


def test_render_frames():
    env = ForagingEnv(render_mode="rgb_array", **SHORT)
    env.reset(seed=3)
    for _ in range(5):
        env.step(env.scripted_action())
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    venv = ForagingVectorEnv(2, render_mode="rgb_array", **SHORT)
    venv.reset(seed=0)
    frames = venv.render()
    assert len(frames) == 2 and not np.array_equal(frames[0], frames[1])


def test_human_mode_without_display_is_a_clear_error(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    with pytest.raises(RuntimeError, match="needs a display.*rgb_array"):
        ForagingEnv(render_mode="human")


def test_step_errors():
    env = ForagingEnv(lifetime=0.1)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0]))
    env.step(np.zeros(2))
    env.step(np.zeros(2))
    with pytest.raises(RuntimeError, match="truncated"):
        env.step(np.zeros(2))
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)

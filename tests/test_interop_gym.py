"""Gymnasium interop: the env API checks, and env episodes equal native rollouts bit for bit."""

import warnings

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


def _no_display(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")


def test_human_mode_without_display_is_a_clear_error(monkeypatch):
    _no_display(monkeypatch)
    with pytest.raises(RuntimeError, match="needs a display.*rgb_array"):
        ForagingEnv(render_mode="human")


def test_human_mode_through_make_without_display_is_the_same_error(monkeypatch):
    """gymnasium.make must hand "human" to the env, not substitute its pygame wrapper."""
    _no_display(monkeypatch)
    with pytest.raises(RuntimeError, match="needs a display.*rgb_array"):
        gym.make(interop.FORAGING_ID, render_mode="human")
    env = ForagingEnv(render_mode="rgb_array")
    assert env.metadata["render_modes"] == ["rgb_array"]  # what the env checkers try here
    assert ForagingEnv.metadata["render_modes"] == ["rgb_array", "human"]  # what make reads
    monkeypatch.setenv("DISPLAY", ":0")
    assert ForagingEnv().metadata["render_modes"] == ["rgb_array", "human"]


def test_symmetric_action_box_is_float32_and_maps_to_the_same_wheels():
    env = gym.make(interop.FORAGING_ID, action_box="symmetric", **SHORT)
    box = env.action_space
    assert box.dtype == np.float32 and (box.low == -1).all() and (box.high == 1).all()
    check_env(env.unwrapped)
    unit = ForagingEnv(**SHORT)
    assert unit.action_space.dtype == np.float64 and (unit.action_space.low == 0).all()
    rng = np.random.default_rng(3)
    a = rng.uniform(-1, 1, (200, 2)).astype(np.float32)
    wheels = (a.astype(np.float64) + 1.0) * 0.5
    sym, uni = iter(a), iter(wheels)
    xs, rs = _run(env, lambda obs: next(sym), 11)
    xu, ru = _run(unit, lambda obs: next(uni), 11)
    np.testing.assert_array_equal(xs, xu)
    np.testing.assert_array_equal(rs, ru)
    venv = ForagingVectorEnv(2, action_box="symmetric", **SHORT)
    assert venv.single_action_space == box and venv.action_space.shape == (2, 2)
    with pytest.raises(ValueError, match="action_box.*'unit' or 'symmetric'"):
        ForagingEnv(action_box=(-1, 1))


def test_vector_env_restart_starts_the_next_episodes_now():
    world = {"lifetime": 0.5, "environment": "changing"}  # T = 10
    venv, ref = ForagingVectorEnv(3, **world), ForagingVectorEnv(3, **world)
    venv.reset(seed=40)
    ref.reset(seed=40)
    a = np.full((3, 2), 0.7)
    for _ in range(10):
        venv.step(a)
        _, _, _, trunc, _ = ref.step(a)
    assert trunc.all()
    obs, info = venv.restart(np.array([True, False, True]))
    want, winfo = ref.step(a)[0], ref._infos()  # NEXT_STEP: the next step restarts them
    np.testing.assert_array_equal(obs[[0, 2]], want[[0, 2]])
    np.testing.assert_array_equal(info["episode_seed"][[0, 2]], winfo["episode_seed"][[0, 2]])
    assert info["step"].tolist() == [0, 10, 0]


def test_sb3_vec_env_adapter():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env as sb3_check_env
    from stable_baselines3.common.vec_env import VecEnv

    from evobrains.interop.sb3 import ForagingSB3VecEnv

    world = {"lifetime": 0.5, "environment": "changing"}  # T = 10
    env = ForagingSB3VecEnv(3, **world)
    assert isinstance(env, VecEnv) and env.num_envs == 3
    assert env.action_space.dtype == np.float32 and env.action_space.shape == (2,)
    singles = [ForagingEnv(action_box="symmetric", **world) for _ in range(3)]
    env.seed(100)
    obs = env.reset()
    want = [e.reset(seed=100 + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(obs, np.array(want))
    assert [i["episode_seed"] for i in env.reset_infos] == [100, 101, 102]
    rng = np.random.default_rng(1)
    for step in range(25):
        a = rng.uniform(-1, 1, (3, 2)).astype(np.float32)
        obs, rew, dones, infos = env.step(a)
        assert rew.dtype == np.float32 and dones.all() == (step in (9, 19)) == dones.any()
        for i, e in enumerate(singles):
            so, sr, _, st, _ = e.step(a[i])
            assert rew[i] == sr and dones[i] == st
            if st:
                np.testing.assert_array_equal(infos[i]["terminal_observation"], so)
                assert infos[i]["TimeLimit.truncated"]
                assert infos[i]["episode_seed"] == e.episode_seed  # the info of the last step
                so = e.reset()[0]  # the next episode, from the env's own generator
                assert env.reset_infos[i]["episode_seed"] == e.episode_seed
            np.testing.assert_array_equal(obs[i], so)
    assert env.get_attr("render_mode") == [None] * 3
    assert env.env_method("scripted_actions")[0].shape == (3, 2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the symmetric float32 box draws no advice from SB3
        sb3_check_env(ForagingEnv(action_box="symmetric", **world), warn=True)
    env.close()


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

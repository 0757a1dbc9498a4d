"""Gymnasium environments of the foraging world, stepped by its compiled kernel.

``ForagingEnv`` (one episode) and ``ForagingVectorEnv`` (n episodes in one kernel call) run
:func:`evobrains.worlds.foraging.stepping.world_step`, built from the same @njit world functions
as the native rollout (sensing, drive, visits), so no physics is written twice.

Seeds. ``reset(seed=s)`` starts the episode the native rollout runs with the uint64 episode
seed ``s``: ``ForagingProblem(world, brain, run_seed).evaluate(g, [[s]])``,
``evaluate_policy("scripted", [s])``. The landmark layout is the run's, fixed by ``run_seed``
(``seeding.world_seed(run_seed, layout_index)``). ``reset()`` without a seed draws the next
episode seed from ``np_random`` (seeded by the last seeded reset), so a sequence of episodes
after ``reset(seed=s)`` is reproducible.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._extras import require

gym = require("gymnasium", "evobrains.interop.ForagingEnv")
from gymnasium import spaces  # noqa: E402
from gymnasium.utils import seeding  # noqa: E402
from gymnasium.vector import AutoresetMode, VectorEnv  # noqa: E402
from gymnasium.vector.utils import batch_space  # noqa: E402

from ..worlds.foraging import ForagingParams, make_world  # noqa: E402
from ..worlds.foraging import stepping as K  # noqa: E402
from . import render as R  # noqa: E402

__all__ = ["ForagingEnv", "ForagingVectorEnv"]

_TRAIL = 400  # control steps of trail drawn behind the robot


def _render_modes() -> list[str]:
    """The render modes that work here: ``"human"`` only where a window can open."""
    return ["rgb_array"] + (["human"] if R.has_display() else [])


def _action_box(action_box: object) -> spaces.Box:
    """One action (2,): ``"unit"`` Box(0, 1) float64 (the wheel outputs themselves) or
    ``"symmetric"`` Box(-1, 1) float32 (wheel output = (a + 1) / 2)."""
    if action_box == "unit":
        return spaces.Box(0.0, 1.0, (2,), np.float64)
    if action_box == "symmetric":
        return spaces.Box(-1.0, 1.0, (2,), np.float32)
    raise ValueError(f"action_box: got {action_box!r}; allowed: 'unit' or 'symmetric'")


def _episode_seed(seed: object) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**64:
        raise ValueError(f"seed: got {seed!r}; allowed: an integer in [0, 2**64) or None")
    return int(seed)


def _world(run_seed: int, world: dict[str, Any]) -> tuple[ForagingParams, np.ndarray, Any]:
    """Params from keyword arguments (unknown or bad ones: one ConfigError line)."""
    p = ForagingParams.from_dict(world)
    landmarks, consts = make_world(p, run_seed)
    return p, landmarks, consts


class _Episodes:
    """n episodes of the compiled world: the arrays ``world_reset`` / ``world_step`` update."""

    def __init__(self, n: int, n_in: int) -> None:
        self.f = np.zeros((len(K.F_ROWS), n))
        self.r = np.zeros((4, n), dtype=np.uint64)
        self.inside = np.zeros((3, n))
        self.tact = np.zeros((3, n))
        self.it = np.zeros((len(K.I_ROWS), n), dtype=np.int64)
        self.x = np.zeros((n_in, n))
        self.trail = np.zeros((n, _TRAIL, 2))

    def arrays(self) -> tuple:
        return self.f, self.r, self.inside, self.tact, self.it, self.x

    def record(self) -> None:
        t = self.it[1] % _TRAIL
        self.trail[np.arange(t.size), t] = self.f[:2].T

    def trail_of(self, e: int) -> np.ndarray:
        t = int(self.it[1, e])
        keep = self.trail[e, : min(t + 1, _TRAIL)]
        return keep if t < _TRAIL else np.roll(self.trail[e], -(t % _TRAIL) - 1, axis=0)


def _check_actions(a: np.ndarray, n: int, box: str = "unit") -> np.ndarray:
    """(n, 2) float64 wheel outputs of actions in ``box`` (the kernel clips them to [0, 1])."""
    out = np.ascontiguousarray(np.asarray(a, dtype=np.float64).reshape(n, 2))
    if not np.all(np.isfinite(out)):
        allowed = "in [0, 1]" if box == "unit" else "in [-1, 1]"
        raise ValueError(f"action: got {a!r}; allowed: finite wheel outputs {allowed}")
    if box == "symmetric":
        out = (out + 1.0) * 0.5
    return out


class ForagingEnv(gym.Env):
    """Cyber Rodent foraging (Capi & Doya 2005) as a Gymnasium environment.

    ## Description
    A two-wheeled robot in a square arena with food (red), water (blue) and nest (green)
    must visit them in the cyclic order food, nest, water, nest. It is the world of
    :class:`evobrains.worlds.foraging.ForagingProblem` (whose docstring is the full spec),
    stepped one control period at a time by the same compiled functions.

    ## Observation Space
    ``Box(0, 1, (7,), float64)`` (6 with ``tactile_units=2``):

    | index | name    | min | max | meaning                                                  |
    |-------|---------|-----|-----|----------------------------------------------------------|
    | 0     | angle   | 0   | 1   | nearest landmark in view (0: 45 deg right, 1: left) + noise|
    | 1-3   | R, G, B | 0   | 1   | its colour (food R, nest G, water B); 0 when none in view |
    | 4     | T_food  | 0   | 1   | 1 while on the food reached in order                      |
    | 5     | T_water | 0   | 1   | 1 while on the water reached in order                     |
    | 6     | T_nest  | 0   | 1   | 1 while on the nest reached in order (3 tactile units)    |

    ## Action Space
    ``Box(0, 1, (2,), float64)``: left and right wheel outputs; speed ``max_speed * a``
    (m/s). Values outside [0, 1] are clipped; non-finite values are an error. With
    ``action_box="symmetric"``: ``Box(-1, 1, (2,), float32)``, the wheel output being
    ``(a + 1) / 2`` (the box deep-RL libraries such as Stable-Baselines3 expect).

    ## Rewards
    +1 for entering the reach of the next landmark of the sequence (which advances), -1 for
    entering another (nest visits 0 with ``nest_reward=False``). The return of an episode is
    the native fitness.

    ## Starting State
    Position uniform in the arena and heading uniform in [0, 2 pi), from the episode seed.

    ## Episode End
    Never terminated; truncated after ``lifetime / control_period`` steps (2000).

    ## Info
    ``goal`` (landmark the sequence expects, 0 food, 1 water, 2 nest), ``visit`` (landmark
    entered this step, -1 none), ``step``, ``episode_seed``.

    ## Arguments
    ``ForagingEnv(render_mode=None, *, run_seed=0, action_box="unit", **world)``: ``world`` are
    :class:`~evobrains.worlds.foraging.ForagingParams` fields (``environment="changing"``,
    ``tactile_units=2``, ``lifetime=20.0``, ...); a misspelt one is a ``ConfigError``.
    ``run_seed`` fixes the landmark layout as a run's seed does. ``render_mode``:
    ``"rgb_array"`` or ``"human"`` (a matplotlib window; needs a display, or it raises a
    RuntimeError that says so, also through ``gymnasium.make``). ``action_box``: ``"unit"``
    or ``"symmetric"`` (see Action Space).

    ``gymnasium.make("evobrains/Foraging-v0", **kwargs)`` after ``import evobrains.interop``.
    """

    # The class declares every mode it implements, so that gymnasium.make hands "human" to
    # __init__ (which says when no display exists) instead of substituting its pygame
    # HumanRendering wrapper; an instance's metadata lists the modes that work here, which
    # is what the env checkers read.
    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 20}

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        run_seed: int = 0,
        action_box: str = "unit",
        **world: Any,
    ) -> None:
        self.action_space = _action_box(action_box)
        self.action_box = action_box
        self.world, self.landmarks, self.consts = _world(run_seed, world)
        self.run_seed = run_seed
        n_in = self.world.n_inputs
        self.observation_space = spaces.Box(0.0, 1.0, (n_in,), np.float64)
        self.metadata = {
            **self.metadata,
            "render_modes": _render_modes(),
            "render_fps": round(1.0 / self.world.control_period),
        }
        if render_mode is not None and render_mode not in ("rgb_array", "human"):
            raise ValueError(
                f"render_mode: got {render_mode!r}; allowed: None, 'rgb_array', 'human'"
            )
        self.render_mode = render_mode
        self._window = R.HumanWindow("evobrains foraging", 20) if render_mode == "human" else None
        self._ep = _Episodes(1, n_in)
        self.episode_seed: int | None = None

    # -- the Gymnasium API -----------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        """Start episode ``seed`` (the native uint64 episode seed), or the next one drawn
        from ``np_random`` when ``seed`` is None."""
        if seed is not None:
            _episode_seed(seed)
        super().reset(seed=seed)
        s = seed if seed is not None else int(self.np_random.integers(2**64, dtype=np.uint64))
        self.episode_seed = int(s)
        K.world_reset(
            np.ones(1, np.bool_),
            np.array([s], dtype=np.uint64),
            self.landmarks,
            self.consts,
            *self._ep.arrays(),
        )
        self._ep.record()
        if self.render_mode == "human":
            self.render()
        return self._ep.x[:, 0].copy(), self._info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        if self.episode_seed is None:
            raise RuntimeError("step() before reset(): call reset() first")
        if self._ep.it[1, 0] >= self.consts.steps:
            raise RuntimeError("step() after the episode was truncated: call reset()")
        acts = _check_actions(action, 1, self.action_box)
        K.world_step(acts, self.landmarks, self.consts, *self._ep.arrays())
        self._ep.record()
        truncated = bool(self._ep.it[1, 0] >= self.consts.steps)
        if self.render_mode == "human":
            self.render()
        return self._ep.x[:, 0].copy(), float(self._ep.f[9, 0]), False, truncated, self._info()

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: pass render_mode='rgb_array'")
            return None
        frame = _frame(self, 0)
        if self.render_mode == "human":
            assert self._window is not None
            self._window.show(frame)
            return None
        return frame

    def close(self) -> None:
        if self._window is not None:
            self._window.close()

    # -- beyond the API: the privileged state --------------------------------------------
    def scripted_action(self) -> np.ndarray:
        """The wheels (2,) the native ``scripted`` policy would set now (it knows the layout
        and the sequence): step with it to replay ``evaluate_policy("scripted", [seed])``."""
        out = np.zeros((1, 2))
        K.scripted_actions(self.landmarks, self.consts, self._ep.f, self._ep.it, out)
        return out[0]

    @property
    def pose(self) -> np.ndarray:
        """(x m, y m, heading rad) of the robot."""
        f = self._ep.f[:, 0]
        return np.array([f[0], f[1], np.arctan2(f[3], f[2])])

    def _info(self) -> dict[str, Any]:
        it = self._ep.it[:, 0]
        return {
            "goal": int(it[3]),
            "visit": int(it[2]),
            "step": int(it[1]),
            "episode_seed": self.episode_seed,
        }


def _phase_landmarks(env: Any, e: int) -> np.ndarray:
    return env.landmarks[K.layout_phase(int(env._ep.it[1, e]), env.consts)]


def _frame(env: Any, e: int) -> np.ndarray:
    f = env._ep.f[:, e]
    pose = np.array([f[0], f[1], np.arctan2(f[3], f[2])])
    return R.foraging_frame(
        env.world.arena_size,
        _phase_landmarks(env, e),
        env.world.reach_radius,
        pose,
        env._ep.trail_of(e),
        int(env._ep.it[3, e]),
    )


class ForagingVectorEnv(VectorEnv):
    """``num_envs`` foraging episodes stepped together by one call of the compiled
    ``world_step`` (the world of :class:`ForagingEnv`; same spaces, batched).

    ## Autoreset
    ``metadata["autoreset_mode"] = AutoresetMode.NEXT_STEP`` (Gymnasium's default): the
    ``step`` that truncates an episode returns its last observation; the next ``step``
    ignores that environment's action, starts its next episode and returns that episode's
    first observation with reward 0 and ``terminated = truncated = False``. Episodes have a
    fixed length and are never terminated early, so environments reset together stay in step.

    ## Seeds
    ``reset(seed=s)`` gives environment i the episode seed ``s + i`` (a list gives one seed
    per environment) and seeds its generator, as ``ForagingEnv.reset(seed=s + i)`` does; every
    later episode of environment i (autoreset, or ``reset()``) draws its seed from that
    generator, so environment i replays ``ForagingEnv``'s sequence of episodes exactly.

    ## Info
    Arrays (num_envs,) with Gymnasium's ``_key`` masks: ``goal``, ``visit``, ``step``,
    ``episode_seed``.

    ## Arguments
    ``ForagingVectorEnv(num_envs, *, render_mode=None, run_seed=0, action_box="unit",
    **world)`` as :class:`ForagingEnv`; ``render()`` returns one frame per environment.
    :meth:`restart` starts chosen environments' next episodes at once (what a same-step
    autoreset, as Stable-Baselines3's ``VecEnv`` does, needs:
    :class:`evobrains.interop.sb3.ForagingSB3VecEnv`).
    ``gymnasium.make_vec("evobrains/Foraging-v0", num_envs=n, **kwargs)`` builds it.
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": 20,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int,
        *,
        render_mode: str | None = None,
        run_seed: int = 0,
        action_box: str = "unit",
        **world: Any,
    ) -> None:
        if (
            isinstance(num_envs, bool)
            or not isinstance(num_envs, (int, np.integer))
            or num_envs < 1
        ):
            raise ValueError(f"num_envs: got {num_envs!r}; allowed: an integer >= 1")
        self.world, self.landmarks, self.consts = _world(run_seed, world)
        self.run_seed, self.num_envs = run_seed, int(num_envs)
        n_in = self.world.n_inputs
        self.single_observation_space = spaces.Box(0.0, 1.0, (n_in,), np.float64)
        self.single_action_space = _action_box(action_box)
        self.action_box = action_box
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: got {render_mode!r}; allowed: None, 'rgb_array'")
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.world.control_period)}
        self._ep = _Episodes(self.num_envs, n_in)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._seeds = np.zeros(self.num_envs, dtype=np.uint64)
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)
        self._started = False

    def _draw(self, e: int) -> int:
        if self._rngs[e] is None:
            self._rngs[e] = seeding.np_random(None)[0]
        return int(self._rngs[e].integers(2**64, dtype=np.uint64))

    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        """Start every environment's next episode (see Seeds)."""
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
            self._np_random, self._np_random_seed = seeding.np_random(int(seed))
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed: got {len(seeds)} seeds; allowed: one per env ({n})")
        for e, s in enumerate(seeds):
            if s is None:
                self._seeds[e] = self._draw(e)
            else:
                self._rngs[e] = seeding.np_random(_episode_seed(s))[0]
                self._seeds[e] = s
        K.world_reset(
            np.ones(n, np.bool_), self._seeds, self.landmarks, self.consts, *self._ep.arrays()
        )
        self._ep.record()
        self._autoreset[:] = False
        self._started = True
        return self._ep.x.T.copy(), self._infos()

    def step(self, actions: np.ndarray) -> tuple:
        """Step all environments; those whose episode ended last step start the next one."""
        if not self._started:
            raise RuntimeError("step() before reset(): call reset() first")
        acts = _check_actions(actions, self.num_envs, self.action_box)
        K.world_step(acts, self.landmarks, self.consts, *self._ep.arrays())
        done = self._autoreset
        if done.any():
            for e in np.flatnonzero(done):
                self._seeds[e] = self._draw(int(e))
            K.world_reset(done, self._seeds, self.landmarks, self.consts, *self._ep.arrays())
        self._ep.record()
        reward = np.where(done, 0.0, self._ep.f[9])
        truncated = (self._ep.it[1] >= self.consts.steps) & ~done
        terminated = np.zeros(self.num_envs, dtype=np.bool_)
        self._autoreset = truncated.copy()
        return self._ep.x.T.copy(), reward, terminated, truncated, self._infos()

    def restart(self, mask: np.ndarray) -> tuple[np.ndarray, dict]:
        """Start the next episode of the environments in ``mask`` (num_envs,) now, with the
        seeds the NEXT_STEP autoreset would draw, and cancel their pending autoreset.
        Returns (observations, infos) of all environments, as ``step`` does."""
        if not self._started:
            raise RuntimeError("restart() before reset(): call reset() first")
        done = np.asarray(mask, dtype=np.bool_).reshape(self.num_envs)
        for e in np.flatnonzero(done):
            self._seeds[e] = self._draw(int(e))
        K.world_reset(done, self._seeds, self.landmarks, self.consts, *self._ep.arrays())
        self._ep.record()
        self._autoreset &= ~done
        return self._ep.x.T.copy(), self._infos()

    def render(self) -> tuple[np.ndarray, ...] | None:
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: pass render_mode='rgb_array'")
            return None
        return tuple(_frame(self, e) for e in range(self.num_envs))

    def scripted_actions(self) -> np.ndarray:
        """(num_envs, 2): the native ``scripted`` policy's wheels for every environment."""
        out = np.zeros((self.num_envs, 2))
        K.scripted_actions(self.landmarks, self.consts, self._ep.f, self._ep.it, out)
        return out

    def _infos(self) -> dict[str, Any]:
        it, ones = self._ep.it, np.ones(self.num_envs, dtype=np.bool_)
        out: dict[str, Any] = {}
        for k, v in (
            ("goal", it[3]),
            ("visit", it[2]),
            ("step", it[1]),
            ("episode_seed", self._seeds),
        ):
            out[k], out["_" + k] = v.copy(), ones.copy()
        return out

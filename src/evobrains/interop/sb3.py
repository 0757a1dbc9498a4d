"""Stable-Baselines3's ``VecEnv`` over :class:`~evobrains.interop.ForagingVectorEnv`.

SB3 does not take a Gymnasium ``VectorEnv``: it has its own ``VecEnv`` (``step_async`` /
``step_wait``, same-step autoreset with ``info["terminal_observation"]``, ``seed()`` before
``reset()``). :class:`ForagingSB3VecEnv` is that interface over one ``ForagingVectorEnv``, so
the n episodes are still stepped by one call of the compiled world::

    from stable_baselines3 import PPO
    from evobrains.interop.sb3 import ForagingSB3VecEnv

    env = ForagingSB3VecEnv(16, environment="changing")   # Box(-1, 1) float32 actions
    PPO("MlpPolicy", env).learn(100_000)

Episodes: ``seed(s)`` then ``reset()`` gives environment i the native episode seed ``s + i``
(as ``ForagingVectorEnv.reset(seed=s)``); the episode after it is the one the vector env's
NEXT_STEP autoreset would start, so environment i runs ``ForagingEnv``'s sequence of episodes
exactly. The step that ends an episode returns the first observation of the next one, the last
observation in ``info["terminal_observation"]`` and ``info["TimeLimit.truncated"] = True``
(episodes are never terminated, only truncated at ``lifetime / control_period`` steps).

Needs stable-baselines3 (imported when this module is, never by ``import evobrains``):
``pip install stable-baselines3``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from ._extras import require

INSTALL_SB3 = "pip install 'evobrains[sb3]' (stable-baselines3, sb3-contrib)"
_vec_env = require(
    "stable_baselines3.common.vec_env", "evobrains.interop.sb3.ForagingSB3VecEnv", INSTALL_SB3
)
from .foraging_env import ForagingVectorEnv  # noqa: E402

__all__ = ["ForagingSB3VecEnv", "INSTALL_SB3"]

_INFO_KEYS = ("goal", "visit", "step", "episode_seed")


class ForagingSB3VecEnv(_vec_env.VecEnv):
    """``num_envs`` foraging episodes as an SB3 ``VecEnv`` (see the module docstring).

    Args:
        num_envs: number of environments, or a built :class:`ForagingVectorEnv` to wrap.
        action_box: ``"symmetric"`` (default: ``Box(-1, 1, (2,), float32)``, wheel output
            ``(a + 1) / 2``, the box SB3 recommends) or ``"unit"`` (``Box(0, 1)`` float64,
            the wheel outputs themselves).
        **kwargs: ``render_mode``, ``run_seed`` and ``ForagingParams`` fields, as for
            :class:`ForagingVectorEnv` (only when ``num_envs`` is a number).
    """

    def __init__(
        self, num_envs: int | ForagingVectorEnv, *, action_box: str = "symmetric", **kwargs: Any
    ) -> None:
        if isinstance(num_envs, ForagingVectorEnv):
            if kwargs:
                raise ValueError(
                    f"kwargs: got {sorted(kwargs)}; allowed: none when wrapping a built env"
                )
            self.venv = num_envs
        else:
            self.venv = ForagingVectorEnv(num_envs, action_box=action_box, **kwargs)
        v = self.venv
        super().__init__(v.num_envs, v.single_observation_space, v.single_action_space)
        self._actions: np.ndarray | None = None

    # -- the VecEnv API ----------------------------------------------------------------------
    def reset(self) -> np.ndarray:
        """Start every environment's next episode: seeds from :meth:`seed` when given."""
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        obs, info = self.venv.reset(seed=seeds)
        self.reset_infos = self._split(info)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async(): call step(actions)")
        obs, reward, terminated, truncated, info = self.venv.step(self._actions)
        self._actions = None
        dones = terminated | truncated
        infos = self._split(info)
        if dones.any():
            last = obs
            obs, info = self.venv.restart(dones)
            new = self._split(info)
            for e in np.flatnonzero(dones):
                infos[e]["terminal_observation"] = last[e].copy()
                infos[e]["TimeLimit.truncated"] = bool(truncated[e] and not terminated[e])
                self.reset_infos[e] = new[e]
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        frames = self.venv.render()
        return [None] * self.num_envs if frames is None else list(frames)

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        """The vector env's attribute, once per index (the environments share it)."""
        value = getattr(self.venv, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        raise AttributeError(
            f"set_attr({attr_name!r}): the environments share one compiled world; "
            "build a new ForagingSB3VecEnv with the setting instead"
        )

    def env_method(
        self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
    ) -> list[Any]:
        """Call the vector env's method once and give its result for each index."""
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    # -- helpers ------------------------------------------------------------------------------
    def scripted_actions(self) -> np.ndarray:
        """(num_envs, 2): the native ``scripted`` policy's wheels, in this action box."""
        wheels = self.venv.scripted_actions()
        if self.venv.action_box == "symmetric":
            return (wheels * 2.0 - 1.0).astype(np.float32)
        return wheels

    def _indices(self, indices: Any) -> Iterable[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, (int, np.integer)):
            return [int(indices)]
        return list(indices)

    def _split(self, info: dict[str, Any]) -> list[dict[str, Any]]:
        return [{k: int(info[k][e]) for k in _INFO_KEYS} for e in range(self.num_envs)]

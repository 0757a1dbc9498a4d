"""The compiled foraging world stepped from outside: n independent episodes, one control
step at a time, with the actions given (``evobrains.interop``'s ``ForagingEnv`` and
``ForagingVectorEnv``).

The same inlined physics as the brain rollout (:mod:`.brain_rollout`), called in the same
order, so an episode stepped here with the actions a rollout's policy took gives that
rollout's rewards bit for bit. Each episode keeps its own step counter, so episodes may be at
different times.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .physics import (
    FOOD,
    NEST,
    WATER,
    WorldConsts,
    clip,
    draw_noise,
    end_step_agent,
    layout_phase,
    scripted_wheels,
    sense,
    set_wheels,
    start_agent,
    substep_agent,
    target_landmark,
)

__all__ = ["world_reset", "world_step", "scripted_actions", "F_ROWS", "I_ROWS"]

# rows of the stepping state: float64 rows, then int64 rows
F_ROWS = ("px", "py", "hc", "hs", "z", "spare", "v", "cw", "sw", "reward")
I_ROWS = ("target", "t", "visit", "goal")


# -- driver 2: n episodes, one control step at a time, actions from outside -----------------
@njit(cache=True, inline="always", error_model="numpy")
def _observe(e: int, lm: np.ndarray, w: WorldConsts, f: np.ndarray, r: np.ndarray,
             tact: np.ndarray, it: np.ndarray, x: np.ndarray) -> None:  # fmt: skip
    """Episode ``e`` at its step ``t``: the noise draw and the inputs, as the rollout does."""
    t = it[1, e]
    ph = layout_phase(t, w)
    if t % 2 == 0:
        draw_noise(e, r[0], r[1], r[2], r[3], f[4], f[5])
    else:
        f[4, e] = f[5, e]
    sense(e, e + 1, f[0], f[1], f[2], f[3], f[4], tact, lm[ph, FOOD, 0], lm[ph, FOOD, 1],
          lm[ph, WATER, 0], lm[ph, WATER, 1], lm[ph, NEST, 0], lm[ph, NEST, 1], w, x)  # fmt: skip
    it[3, e] = target_landmark(it[0, e])


@njit(cache=True, error_model="numpy")
def world_reset(mask: np.ndarray, seeds: np.ndarray, lm: np.ndarray, w: WorldConsts,
                f: np.ndarray, r: np.ndarray, inside: np.ndarray, tact: np.ndarray,
                it: np.ndarray, x: np.ndarray) -> None:  # fmt: skip
    """Start episode e (where ``mask[e]``) from ``seeds[e]`` (uint64, the rollout's episode
    seed) and write its first inputs ``x[:, e]``.

    State (n episodes): ``f`` (len(F_ROWS), n) float64, ``r`` (4, n) uint64 generator state,
    ``inside`` and ``tact`` (3, n) float64, ``it`` (len(I_ROWS), n) int64, ``x`` (n_in, n).
    """
    for e in range(mask.shape[0]):
        if not mask[e]:
            continue
        start_agent(e, seeds[e], lm, w, f[0], f[1], f[2], f[3], r[0], r[1], r[2], r[3], inside)
        for j in range(3):
            tact[j, e] = 0.0
        f[4, e] = 0.0
        f[5, e] = 0.0
        f[9, e] = 0.0
        it[0, e] = w.start
        it[1, e] = 0
        it[2, e] = -1
        _observe(e, lm, w, f, r, tact, it, x)


@njit(cache=True, error_model="numpy")
def world_step(actions: np.ndarray, lm: np.ndarray, w: WorldConsts, f: np.ndarray,
               r: np.ndarray, inside: np.ndarray, tact: np.ndarray, it: np.ndarray,
               x: np.ndarray) -> None:  # fmt: skip
    """One control step of every episode with wheel outputs ``actions`` (n, 2) (clipped to
    [0, 1]): drive, substeps, visits; the step's reward is ``f[9]``, the landmark entered
    ``it[2]`` (-1: none); then ``it[1]`` (the step count) advances and ``x`` holds the next
    inputs. The caller ends episodes at ``it[1] == w.steps``."""
    for e in range(actions.shape[0]):
        ph = layout_phase(it[1, e], w)
        fx, fy = lm[ph, FOOD, 0], lm[ph, FOOD, 1]
        wx, wy = lm[ph, WATER, 0], lm[ph, WATER, 1]
        nx, ny = lm[ph, NEST, 0], lm[ph, NEST, 1]
        yl = clip(actions[e, 0], 0.0, 1.0)
        yr = clip(actions[e, 1], 0.0, 1.0)
        set_wheels(e, yl, yr, w, f[6], f[7], f[8], f[9], it[2])
        for _ in range(w.substeps):
            substep_agent(e, f[0], f[1], f[2], f[3], f[6], f[7], f[8], inside, tact, it[0],
                          f[9], it[2], fx, fy, wx, wy, nx, ny, w)  # fmt: skip
        end_step_agent(e, f[2], f[3])
        it[1, e] += 1
        _observe(e, lm, w, f, r, tact, it, x)


@njit(cache=True, error_model="numpy")
def scripted_actions(lm: np.ndarray, w: WorldConsts, f: np.ndarray, it: np.ndarray,
                     out: np.ndarray) -> None:  # fmt: skip
    """``out`` (n, 2): the scripted policy's wheels for every episode's present state (the
    rollout's ``scripted`` policy, from the same function)."""
    for e in range(out.shape[0]):
        ph = layout_phase(it[1, e], w)
        out[e, 0], out[e, 1] = scripted_wheels(
            f[0, e], f[1, e], f[2, e], f[3, e], it[3, e], lm[ph, FOOD, 0], lm[ph, FOOD, 1],
            lm[ph, WATER, 0], lm[ph, WATER, 1], lm[ph, NEST, 0], lm[ph, NEST, 1],
        )  # fmt: skip

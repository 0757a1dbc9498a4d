"""One Cyber Rodent in the foraging world, as compiled per-agent functions: the physics that
both compiled drivers inline (:mod:`.brain_rollout`'s brain rollout and
:mod:`.stepping`'s stepping from outside) and that :mod:`.reference` spells out.

Each function acts on column ``a`` of structure-of-arrays state (``px[a]``, ``inside[j, a]``,
...) or on one agent's values: :func:`start_agent`, :func:`draw_noise`, :func:`sense` (a
range of agents: as one loop it keeps its SIMD form when inlined), :func:`scripted_wheels`,
:func:`wheels` / :func:`set_wheels`, :func:`substep` (with :func:`agent_state` and
:func:`store_state`) / :func:`substep_agent`, :func:`unit_heading` / :func:`end_step_agent`.
Math is the branch-free :mod:`...kernels.fastmath`; choices are selects, so a loop over
agents vectorises.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ...kernels import fastmath as fm
from ...kernels import rng

__all__ = [
    "WorldConsts",
    "FOOD",
    "WATER",
    "NEST",
    "SEQUENCE",
    "POLICIES",
    "target_landmark",
    "clip",
    "layout_phase",
    "steer_to",
    "scripted_wheels",
    "start_agent",
    "draw_noise",
    "sense",
    "wheels",
    "set_wheels",
    "substep",
    "agent_state",
    "store_state",
    "substep_agent",
    "unit_heading",
    "end_step_agent",
]

FOOD, WATER, NEST = 0, 1, 2  # landmark ids; colours red, blue, green
SEQUENCE = (FOOD, NEST, WATER, NEST)  # the cycle F-N-W-N; ``target`` indexes it
POLICIES = {"brain": 0, "scripted": 1, "idle": 2, "replay": 3}
_INF = np.inf


class WorldConsts(NamedTuple):
    """Everything the kernel needs from ForagingParams, in kernel units (m, s, rad)."""

    arena: float  # side of the square arena, m
    reach2: float  # squared reach radius, m^2
    cos2_half: float  # cos^2 of half the view angle
    inv_view: float  # 1 / view angle, 1/rad: the angle input's slope
    noise_sd: float  # sd of the angle input's Gaussian noise, input units
    max_speed: float  # wheel rim speed at output 1, m/s
    track: float  # distance between the wheels, m
    dt: float  # physics time step, s
    substeps: int  # physics steps per control step
    steps: int  # control steps per episode
    t_change1: int  # first control step of layout phase 1 (steps + 1: never)
    t_change2: int  # first control step of layout phase 2
    swaps: int  # > 0: phases 0 and 1 alternate, changing this many times, evenly spaced
    n_tactile: int  # 3 (food, water, nest) or 2 (food, water)
    nest_reward: float  # 1.0: nest visits rewarded +-1; 0.0: unrewarded
    start: int  # initial index into SEQUENCE
    policy: int  # POLICIES: 0 brain, 1 scripted, 2 idle, 3 replay (given actions)


# -- one agent's world: inlined into both drivers ---------------------------------------------
@njit(cache=True, inline="always")
def target_landmark(idx: int) -> int:
    """SEQUENCE[idx] without a table lookup: F, N, W, N."""
    return FOOD if idx == 0 else (WATER if idx == 2 else NEST)


@njit(cache=True, inline="always", error_model="numpy")
def clip(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else (hi if v > hi else v)


@njit(cache=True, inline="always")
def layout_phase(t: int, w: WorldConsts) -> int:
    """0 before ``t_change1``, 1 before ``t_change2``, then 2: the row of ``lm`` in use; with
    ``swaps`` (training episodes with more changes), 0 and 1 in turn: a change at each
    step where ``t * (swaps + 1) // steps`` grows."""
    if w.swaps > 0:
        return ((t * (w.swaps + 1)) // w.steps) & 1
    return (1 if t >= w.t_change1 else 0) + (1 if t >= w.t_change2 else 0)


@njit(cache=True, inline="always", error_model="numpy")
def steer_to(px: float, py: float, c: float, s: float, tx: float, ty: float) -> tuple:
    """The scripted policy's wheels (left, right): full speed ahead, turning towards the
    target; in place when it is behind."""
    dx = tx - px
    dy = ty - py
    rel = fm.atan2(c * dy - s * dx, c * dx + s * dy)
    turn = clip(2.0 * rel, -1.0, 1.0)
    base = 1.0 - 0.5 * abs(turn)
    return clip(base - 0.5 * turn, 0.0, 1.0), clip(base + 0.5 * turn, 0.0, 1.0)


@njit(cache=True, inline="always", error_model="numpy")
def scripted_wheels(px: float, py: float, c: float, s: float, goal: int, fx: float,
                    fy: float, wx: float, wy: float, nx: float, ny: float) -> tuple:  # fmt: skip
    """The scripted policy: :func:`steer_to` the landmark ``goal`` (it knows the layout)."""
    tx = fx if goal == FOOD else (wx if goal == WATER else nx)
    ty = fy if goal == FOOD else (wy if goal == WATER else ny)
    return steer_to(px, py, c, s, tx, ty)


@njit(cache=True, inline="always", error_model="numpy")
def start_agent(a: int, seed: np.uint64, lm: np.ndarray, w: WorldConsts, px: np.ndarray,
                py: np.ndarray, hc: np.ndarray, hs: np.ndarray, r0: np.ndarray, r1: np.ndarray,
                r2: np.ndarray, r3: np.ndarray, inside: np.ndarray) -> None:  # fmt: skip
    """Start of an episode (sec. 3.2): the generator from ``seed``, a uniform position and
    heading; starting inside a landmark's reach is not a visit."""
    s0, s1, s2, s3 = rng.seed_state(seed)
    u0, s0, s1, s2, s3 = rng.uniform(s0, s1, s2, s3)
    u1, s0, s1, s2, s3 = rng.uniform(s0, s1, s2, s3)
    u2, s0, s1, s2, s3 = rng.uniform(s0, s1, s2, s3)
    r0[a], r1[a], r2[a], r3[a] = s0, s1, s2, s3
    px[a] = u0 * w.arena
    py[a] = u1 * w.arena
    hs[a], hc[a] = fm.sincos(2.0 * np.pi * u2)
    for j in range(3):
        dx, dy = px[a] - lm[0, j, 0], py[a] - lm[0, j, 1]
        inside[j, a] = 1.0 if dx * dx + dy * dy < w.reach2 else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def draw_noise(a: int, r0: np.ndarray, r1: np.ndarray, r2: np.ndarray, r3: np.ndarray,
               z: np.ndarray, spare: np.ndarray) -> None:  # fmt: skip
    """A Box-Muller pair on even steps: ``z[a]`` now, ``spare[a]`` for the odd step after."""
    u1, s0, s1, s2, s3 = rng.uniform(r0[a], r1[a], r2[a], r3[a])
    u2, s0, s1, s2, s3 = rng.uniform(s0, s1, s2, s3)
    r0[a], r1[a], r2[a], r3[a] = s0, s1, s2, s3
    z[a], spare[a] = rng.normal_pair(u1, u2)


@njit(cache=True, inline="always", error_model="numpy")
def sense(lo: int, hi: int, px: np.ndarray, py: np.ndarray, hc: np.ndarray, hs: np.ndarray,
          z: np.ndarray, tact: np.ndarray, fx: float, fy: float, wx: float, wy: float,
          nx: float, ny: float, w: WorldConsts, x: np.ndarray) -> None:  # fmt: skip
    """The inputs ``x[:, a]`` of agents ``lo <= a < hi``: the nearest landmark in the view
    cone (angle + noise ``z[a]``, colour), then the tactile units."""
    for a in range(lo, hi):
        c, s = hc[a], hs[a]
        best, bj, blat, bfwd = _INF, -1, 0.0, 1.0
        for j in range(3):
            lx = fx if j == 0 else (wx if j == 1 else nx)
            ly = fy if j == 0 else (wy if j == 1 else ny)
            dx, dy = lx - px[a], ly - py[a]
            fwd = c * dx + s * dy
            lat = c * dy - s * dx  # > 0: on the left
            d2 = dx * dx + dy * dy
            vis = fwd > 0.0 and fwd * fwd >= w.cos2_half * d2
            better = vis and d2 < best
            best = d2 if better else best
            bj = j if better else bj
            blat = lat if better else blat
            bfwd = fwd if better else bfwd
        ang = clip(0.5 + fm.atan2(blat, bfwd) * w.inv_view + w.noise_sd * z[a], 0.0, 1.0)
        x[0, a] = ang if bj >= 0 else 0.0
        x[1, a] = 1.0 if bj == FOOD else 0.0  # R
        x[2, a] = 1.0 if bj == NEST else 0.0  # G
        x[3, a] = 1.0 if bj == WATER else 0.0  # B
        x[4, a] = tact[FOOD, a]
        x[5, a] = tact[WATER, a]
        if w.n_tactile == 3:
            x[6, a] = tact[NEST, a]


@njit(cache=True, inline="always", error_model="numpy")
def wheels(yl: float, yr: float, w: WorldConsts) -> tuple:
    """Differential drive (eq. 4): the outputs (left, right) give the advance per substep
    and the rotation per substep as (advance, cos, sin)."""
    vl = w.max_speed * yl
    vr = w.max_speed * yr
    sw, cw = fm.sincos((vr - vl) / w.track * w.dt)
    return 0.5 * (vl + vr) * w.dt, cw, sw


@njit(cache=True, inline="always", error_model="numpy")
def set_wheels(a: int, yl: float, yr: float, w: WorldConsts, v: np.ndarray, cw: np.ndarray,
               sw: np.ndarray, rew: np.ndarray, visit: np.ndarray) -> None:  # fmt: skip
    """:func:`wheels` into ``v[a]``, ``cw[a]``, ``sw[a]``; clears the step's reward."""
    v[a], cw[a], sw[a] = wheels(yl, yr, w)
    rew[a] = 0.0
    visit[a] = -1


@njit(cache=True, inline="always", error_model="numpy")
def _enter(j: int, qx: float, qy: float, lx: float, ly: float, was_in: float, tac: float,
           idx: int, r: float, vj: int, w: WorldConsts) -> tuple:  # fmt: skip
    """Landmark ``j`` at the position (qx, qy): entering its reach is +gain in order (the
    sequence advances, its tactile unit turns on), -gain out of order (sec. 3.2). Returns
    (inside, tactile, idx, reward, visit)."""
    dx, dy = qx - lx, qy - ly
    now = dx * dx + dy * dy < w.reach2
    entered = now and was_in == 0.0
    ok = entered and target_landmark(idx) == j
    bad = entered and target_landmark(idx) != j
    gain = w.nest_reward if j == NEST else 1.0
    r += gain if ok else (-gain if bad else 0.0)
    vj = j if entered else vj
    idx = (idx + 1) & 3 if ok else idx
    tac = 1.0 if ok else (tac if now else 0.0)
    return (1.0 if now else 0.0), tac, idx, r, vj


@njit(cache=True, error_model="numpy")
def substep(q: tuple, v: float, cw: float, sw: float, fx: float, fy: float, wx: float,
            wy: float, nx: float, ny: float, w: WorldConsts) -> tuple:  # fmt: skip
    """One physics substep of one agent, on its values ``q`` = (px, py, c, s, in0, in1, in2,
    t0, t1, t2, idx, r, vj) (:func:`agent_state`): move (walls stop the robot), turn, and
    score visits (:func:`_enter`: food, water, nest in turn); returns the new ``q``. On
    values, a control step's substeps can keep an agent's state in registers.

    Not inlined by numba (``inline="always"`` on five calls doubled the rollout's compile
    time, 47 -> 95 s a brain shape); LLVM inlines it, and the loop over agents that calls it
    still vectorises (measured: the same agent-steps per second)."""
    px, py, c, s, in0, in1, in2, t0, t1, t2, idx, r, vj = q
    qx = clip(px + v * c, 0.0, w.arena)
    qy = clip(py + v * s, 0.0, w.arena)
    c2 = c * cw - s * sw
    s2 = s * cw + c * sw
    in0, t0, idx, r, vj = _enter(0, qx, qy, fx, fy, in0, t0, idx, r, vj, w)
    in1, t1, idx, r, vj = _enter(1, qx, qy, wx, wy, in1, t1, idx, r, vj, w)
    in2, t2, idx, r, vj = _enter(2, qx, qy, nx, ny, in2, t2, idx, r, vj, w)
    return qx, qy, c2, s2, in0, in1, in2, t0, t1, t2, idx, r, vj


@njit(cache=True, inline="always")
def agent_state(a: int, px: np.ndarray, py: np.ndarray, hc: np.ndarray, hs: np.ndarray,
                inside: np.ndarray, tact: np.ndarray, target: np.ndarray, r: float,
                vj: int) -> tuple:  # fmt: skip
    """Column ``a`` of the state arrays, with the step's reward ``r`` and visit ``vj`` so
    far, as :func:`substep`'s values."""
    return (px[a], py[a], hc[a], hs[a], inside[0, a], inside[1, a], inside[2, a],
            tact[0, a], tact[1, a], tact[2, a], target[a], r, vj)  # fmt: skip


@njit(cache=True, inline="always")
def store_state(a: int, q: tuple, px: np.ndarray, py: np.ndarray, hc: np.ndarray,
                hs: np.ndarray, inside: np.ndarray, tact: np.ndarray, target: np.ndarray,
                rew: np.ndarray, visit: np.ndarray) -> None:  # fmt: skip
    """:func:`substep`'s values back into column ``a``."""
    px[a], py[a], hc[a], hs[a] = q[0], q[1], q[2], q[3]
    inside[0, a], inside[1, a], inside[2, a] = q[4], q[5], q[6]
    tact[0, a], tact[1, a], tact[2, a] = q[7], q[8], q[9]
    target[a], rew[a], visit[a] = q[10], q[11], q[12]


@njit(cache=True, inline="always", error_model="numpy")
def substep_agent(a: int, px: np.ndarray, py: np.ndarray, hc: np.ndarray, hs: np.ndarray,
                  v: np.ndarray, cw: np.ndarray, sw: np.ndarray, inside: np.ndarray,
                  tact: np.ndarray, target: np.ndarray, rew: np.ndarray, visit: np.ndarray,
                  fx: float, fy: float, wx: float, wy: float, nx: float, ny: float,
                  w: WorldConsts) -> None:  # fmt: skip
    """:func:`substep` on column ``a`` of the state arrays."""
    q = agent_state(a, px, py, hc, hs, inside, tact, target, rew[a], visit[a])
    q = substep(q, v[a], cw[a], sw[a], fx, fy, wx, wy, nx, ny, w)
    store_state(a, q, px, py, hc, hs, inside, tact, target, rew, visit)


@njit(cache=True, inline="always", error_model="numpy")
def unit_heading(c: float, s: float) -> tuple:
    """The heading (c, s) scaled back to a unit vector."""
    nrm = np.sqrt(c * c + s * s)
    return c / nrm, s / nrm


@njit(cache=True, inline="always", error_model="numpy")
def end_step_agent(a: int, hc: np.ndarray, hs: np.ndarray) -> None:
    """Keep the heading a unit vector."""
    hc[a], hs[a] = unit_heading(hc[a], hs[a])

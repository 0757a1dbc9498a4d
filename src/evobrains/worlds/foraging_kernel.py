"""The compiled foraging rollout: N agents x T steps in one call, vectorised across agents.

Layout (shared/notes/performance.md): agents are cut into blocks of ``block`` rows; each
block's packed brain rows are transposed to (P, B), so every weight and every state
variable is a contiguous vector over agents and LLVM vectorises each loop over ``a``
(AVX-512: 8 agents per instruction). Math is the branch-free :mod:`._fastmath`; choices are
selects. Blocks run in parallel (``prange``); an agent's result depends only on its own
packed row and seed, never on its block, its lane or the thread, so fitness is the same
bit for bit with any thread count or chunking. :mod:`.foraging_ref` is the readable
one-agent version of the same episode; tests require exact agreement.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from ..brains._common import block_step
from . import _fastmath as fm
from . import _rng

__all__ = ["WorldConsts", "rollout", "FOOD", "WATER", "NEST", "SEQUENCE", "POLICIES"]

FOOD, WATER, NEST = 0, 1, 2  # landmark ids; colours red, blue, green
SEQUENCE = (FOOD, NEST, WATER, NEST)  # the cycle F-N-W-N; ``target`` indexes it
POLICIES = {"brain": 0, "scripted": 1, "idle": 2}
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
    n_tactile: int  # 3 (food, water, nest) or 2 (food, water)
    nest_reward: float  # 1.0: nest visits rewarded +-1; 0.0: unrewarded
    start: int  # initial index into SEQUENCE
    policy: int  # POLICIES: 0 brain, 1 scripted, 2 idle


@njit(cache=True, inline="always")
def target_landmark(idx: int) -> int:
    """SEQUENCE[idx] without a table lookup: F, N, W, N."""
    return FOOD if idx == 0 else (WATER if idx == 2 else NEST)


@njit(cache=True, inline="always", error_model="numpy")
def clip(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else (hi if v > hi else v)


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


@njit(cache=True, error_model="numpy")
def _run_block(
    packed: np.ndarray,
    seeds: np.ndarray,
    lm: np.ndarray,
    w: WorldConsts,
    off: np.ndarray,
    dims: tuple[int, int, int, int],
    use_ctx: bool,
    use_mem: bool,
    fit: np.ndarray,
    rec: bool,
    tr_f: np.ndarray,
    tr_i: np.ndarray,
) -> None:
    n_in, n_out, H, M = dims
    n = packed.shape[0]
    W = np.ascontiguousarray(packed.T)  # (P, n): one vector over agents per weight
    px, py, hc, hs = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    r0, r1 = np.empty(n, np.uint64), np.empty(n, np.uint64)
    r2, r3 = np.empty(n, np.uint64), np.empty(n, np.uint64)
    spare, z = np.zeros(n), np.zeros(n)
    inside, tact = np.zeros((3, n)), np.zeros((3, n))
    target = np.full(n, w.start, np.int64)
    x, h, m = np.zeros((n_in, n)), np.zeros((H, n)), np.zeros((M, n))
    y, work = np.zeros((n_out, n)), np.zeros((H + M + 1, n))
    v, cw, sw = np.zeros(n), np.zeros(n), np.zeros(n)
    rew, visit, goal = np.zeros(n), np.zeros(n, np.int64), np.zeros(n, np.int64)
    two_pi = 2.0 * np.pi
    for a in range(n):  # start: seed, random position and heading (sec. 3.2)
        s0, s1, s2, s3 = _rng.seed_state(seeds[a])
        u0, s0, s1, s2, s3 = _rng.uniform(s0, s1, s2, s3)
        u1, s0, s1, s2, s3 = _rng.uniform(s0, s1, s2, s3)
        u2, s0, s1, s2, s3 = _rng.uniform(s0, s1, s2, s3)
        r0[a], r1[a], r2[a], r3[a] = s0, s1, s2, s3
        px[a] = u0 * w.arena
        py[a] = u1 * w.arena
        hs[a], hc[a] = fm.sincos(two_pi * u2)
        for j in range(3):  # starting on a landmark is not a visit
            dx, dy = px[a] - lm[0, j, 0], py[a] - lm[0, j, 1]
            inside[j, a] = 1.0 if dx * dx + dy * dy < w.reach2 else 0.0
        fit[a] = 0.0
    for k in range(H):
        h[k, :] = W[off[7] + k]
    for i in range(M):
        m[i, :] = W[off[8] + i]
    for t in range(w.steps):
        ph = (1 if t >= w.t_change1 else 0) + (1 if t >= w.t_change2 else 0)
        fx, fy = lm[ph, FOOD, 0], lm[ph, FOOD, 1]
        wx, wy = lm[ph, WATER, 0], lm[ph, WATER, 1]
        nx, ny = lm[ph, NEST, 0], lm[ph, NEST, 1]
        # -- noise: a Box-Muller pair every second step
        if t % 2 == 0:
            for a in range(n):
                u1, s0, s1, s2, s3 = _rng.uniform(r0[a], r1[a], r2[a], r3[a])
                u2, s0, s1, s2, s3 = _rng.uniform(s0, s1, s2, s3)
                r0[a], r1[a], r2[a], r3[a] = s0, s1, s2, s3
                z[a], spare[a] = _rng.normal_pair(u1, u2)
        else:
            z[:] = spare
        # -- sensing: nearest landmark in the view cone, its colour, tactile units
        for a in range(n):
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
            goal[a] = target_landmark(target[a])
        # -- the controller
        if w.policy == 0:
            block_step(W, off, dims, use_ctx, use_mem, x, h, m, y, work)
        elif w.policy == 1:
            for a in range(n):
                tl = goal[a]
                tx = fx if tl == FOOD else (wx if tl == WATER else nx)
                ty = fy if tl == FOOD else (wy if tl == WATER else ny)
                y[0, a], y[1, a] = steer_to(px[a], py[a], hc[a], hs[a], tx, ty)
        else:
            y[:] = 0.0
        if rec:
            for a in range(n):
                tr_f[a, t, 0] = px[a]
                tr_f[a, t, 1] = py[a]
                tr_f[a, t, 2] = fm.atan2(hs[a], hc[a])
                col = 3
                for j in range(n_in):
                    tr_f[a, t, col + j] = x[j, a]
                col += n_in
                for k in range(H):
                    tr_f[a, t, col + k] = h[k, a]
                col += H
                for i in range(M):
                    tr_f[a, t, col + i] = m[i, a]
                col += M
                for o in range(n_out):
                    tr_f[a, t, col + o] = y[o, a]
                tr_i[a, t, 0] = goal[a]
        # -- differential drive (eq. 4), integrated in physics substeps
        for a in range(n):
            vl = w.max_speed * y[0, a]
            vr = w.max_speed * y[1, a]
            v[a] = 0.5 * (vl + vr) * w.dt
            sw[a], cw[a] = fm.sincos((vr - vl) / w.track * w.dt)
            rew[a] = 0.0
            visit[a] = -1
        for _ in range(w.substeps):
            for a in range(n):
                c, s = hc[a], hs[a]
                qx = clip(px[a] + v[a] * c, 0.0, w.arena)  # walls stop the robot
                qy = clip(py[a] + v[a] * s, 0.0, w.arena)
                px[a], py[a] = qx, qy
                hc[a] = c * cw[a] - s * sw[a]
                hs[a] = s * cw[a] + c * sw[a]
                idx = target[a]
                r = rew[a]
                vj = visit[a]
                for j in range(3):  # visits: entering the reach radius (sec. 3.2)
                    lx = fx if j == 0 else (wx if j == 1 else nx)
                    ly = fy if j == 0 else (wy if j == 1 else ny)
                    dx, dy = qx - lx, qy - ly
                    now = dx * dx + dy * dy < w.reach2
                    entered = now and inside[j, a] == 0.0
                    ok = entered and target_landmark(idx) == j
                    bad = entered and target_landmark(idx) != j
                    gain = w.nest_reward if j == NEST else 1.0
                    r += gain if ok else (-gain if bad else 0.0)
                    vj = j if entered else vj
                    idx = (idx + 1) & 3 if ok else idx
                    tact[j, a] = 1.0 if ok else (tact[j, a] if now else 0.0)
                    inside[j, a] = 1.0 if now else 0.0
                target[a] = idx
                rew[a] = r
                visit[a] = vj
        for a in range(n):  # keep the heading a unit vector
            c, s = hc[a], hs[a]
            nrm = np.sqrt(c * c + s * s)
            hc[a], hs[a] = c / nrm, s / nrm
            fit[a] += rew[a]
        if rec:
            for a in range(n):
                tr_f[a, t, tr_f.shape[2] - 1] = rew[a]
                tr_i[a, t, 1] = visit[a]


@njit(cache=True, parallel=True, error_model="numpy")
def rollout(
    packed: np.ndarray,
    seeds: np.ndarray,
    lm: np.ndarray,
    w: WorldConsts,
    off: np.ndarray,
    dims: tuple[int, int, int, int],
    use_ctx: bool,
    use_mem: bool,
    block: int,
    rec: bool,
    tr_f: np.ndarray,
    tr_i: np.ndarray,
) -> np.ndarray:
    """Fitness (R,) of R agents: packed brain rows (R, P), seeds (R,) uint64, landmark
    phases ``lm`` (3, 3, 2). With ``rec``, fills ``tr_f`` (R, T, 3 + n_in + H + M + n_out +
    1) and ``tr_i`` (R, T, 2); else they may be empty."""
    R = packed.shape[0]
    fit = np.zeros(R)
    nb = (R + block - 1) // block
    for b in prange(nb):
        lo = b * block
        hi = min(lo + block, R)
        if rec:
            _run_block(packed[lo:hi], seeds[lo:hi], lm, w, off, dims, use_ctx, use_mem,
                       fit[lo:hi], rec, tr_f[lo:hi], tr_i[lo:hi])  # fmt: skip
        else:
            _run_block(packed[lo:hi], seeds[lo:hi], lm, w, off, dims, use_ctx, use_mem,
                       fit[lo:hi], rec, tr_f, tr_i)  # fmt: skip
    return fit

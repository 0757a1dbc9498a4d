"""A short, readable pure-Python twin of one transport episode: the compiled kernel must match it.

It re-derives every step from the spec (detectors, eq. 2 traces, SOM, eq. 3, the Cognitron
rule, moves, eq. 7-10) with plain Python floats and lists. It shares only the layout draw
(:func:`~.physics.make_layout`, integer logic on the episode's PRNG) with the kernel.
The operation order follows the spec formulas, so agreement is exact (bit for bit), which a
chaotic RNN needs: a 1-ulp difference would grow into different moves within a few steps.
For tests only (:meth:`~.problem.TransportProblem.reference_trace`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...brains.multinet import decode_genomes
from ...kernels.rng import splitmix_state
from .physics import make_layout

__all__ = ["episode"]


MOVES = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1), (0, 0)]


def sigmoid(y: float, eps: float) -> float:
    z = -y / eps
    return 0.0 if z > 709.0 else 1.0 / (1.0 + math.exp(z))


def sector(dx: int, dy: int) -> int:
    t = 0.41421356237309503  # tan(22.5 deg)
    ax, ay = abs(dx), abs(dy)
    if ay < t * ax:
        return 0 if dx > 0 else 4
    if ax < t * ay:
        return 2 if dy > 0 else 6
    if dx > 0:
        return 1 if dy > 0 else 7
    return 3 if dy > 0 else 5


def cheb_rect(p: tuple, corner: tuple, size: tuple) -> int:
    (px, py), (x0, y0), (w, h) = p, corner, size
    return max(max(x0 - px, 0, px - (x0 + w - 1)), max(y0 - py, 0, py - (y0 + h - 1)))


def episode(problem: Any, genome: np.ndarray, seed: int) -> dict[str, Any]:
    """One team episode of ``genome`` with episode ``seed`` on ``problem`` (a
    :class:`~.problem.TransportProblem`): positions, F per robot, and robot 0's signed
    recurrent weights at the end."""
    wp, bp, topo = problem.world, problem.brain, problem.topology
    (scal,), (u0,) = decode_genomes(genome[None, :], bp, problem.layout)
    k, alpha, theta, eps, wexc, winh, vs, gam, kap, srate, orate = (float(s) for s in scal)
    R, n, nsom = wp.n_robots, bp.n_neurons, bp.n_som
    pos = np.empty((R, 2), dtype=np.int64)
    obs = np.empty((wp.n_obstacles, 2), dtype=np.int64)
    tx, ty = make_layout.py_func(splitmix_state(np.uint64(seed)), problem.consts, pos, obs)
    pos = [tuple(int(c) for c in p) for p in pos]
    obs_cells = {
        (int(ox) + a, int(oy) + b)
        for ox, oy in obs
        for a in range(wp.obstacle_size)
        for b in range(wp.obstacle_size)
    }
    tsize = (wp.table_width, wp.table_height)
    rows = [list(range(topo.rowptr[i], topo.rowptr[i + 1])) for i in range(n)]
    col, sign = topo.col.tolist(), topo.sign.tolist()
    mag = [[m * (wexc if s > 0 else winh) for m, s in zip(topo.mag.tolist(), sign)] for _ in pos]
    v = topo.v.tolist()
    brains = [
        dict(
            xi=[0.0] * n,
            eta=[0.0] * n,
            zeta=[0.0] * n,
            x=[0.0] * n,
            som=topo.som0.tolist(),
            u=u0.tolist(),
            mag=mag[r],
        )
        for r in range(R)
    ]

    def away(r: int) -> int:
        d = [max(abs(q[0] - pos[r][0]), abs(q[1] - pos[r][1])) for i, q in enumerate(pos) if i != r]
        return int(bool(d) and min(d) > wp.away_range)

    def outsight(r: int) -> int:
        return int(cheb_rect(pos[r], (tx, ty), tsize) > wp.sight_range)

    def sense(r: int) -> list[float]:
        out = [0.0] * 24
        kinds = [
            (
                0,
                wp.sight_range,
                [(tx + a, ty + b) for a in range(tsize[0]) for b in range(tsize[1])],
            ),
            (8, wp.sensor_range, [q for i, q in enumerate(pos) if i != r]),
            (16, wp.sensor_range, sorted(obs_cells)),
        ]
        for base, rng, cells in kinds:
            for cx, cy in cells:
                d = max(abs(cx - pos[r][0]), abs(cy - pos[r][1]))
                if d <= rng:
                    s = base + sector(cx - pos[r][0], cy - pos[r][1])
                    out[s] = max(out[s], (rng + 1 - d) / rng)
        return out

    def think(b: dict, inp: list[float]) -> tuple:
        vi = [sum_seq(v[i][j] * inp[j] for j in range(24)) * vs for i in range(n)]
        x, hist = b["x"], []
        prev, same = -1, 0
        w = [[sign[e] * b["mag"][e] for e in rows[i]] for i in range(n)]
        for _ in range(bp.max_iterations):
            new = []
            for i in range(n):
                s = sum_seq(w[i][q] * x[col[e]] for q, e in enumerate(rows[i]))
                b["xi"][i] = k * b["xi"][i] + vi[i]
                b["eta"][i] = k * b["eta"][i] + s
                b["zeta"][i] = k * b["zeta"][i] - alpha * x[i]
                new.append(sigmoid(b["xi"][i] + b["eta"][i] + b["zeta"][i] - theta, eps))
            x[:] = new
            d2 = [sum_seq((x[i] - m[i]) * (x[i] - m[i]) for i in range(n)) for m in b["som"]]
            c = min(range(nsom), key=lambda u: (d2[u], u))
            for u in range(nsom):
                h = topo.hmat[c, u]
                if h != 0.0:
                    m, a = b["som"][u], srate * h
                    for i in range(n):
                        m[i] += a * (x[i] - m[i])
            hist.append((c, d2[c]))
            same = same + 1 if c == prev else 1
            prev = c
            if same >= bp.settle_iterations:
                break
        last = hist[-bp.settle_iterations :]
        c, dc = last[0]
        for cw, dw in last[1:]:  # the ring buffer's order does not matter: ties are equal
            if dw < dc:
                c, dc = cw, dw
        for i in range(n):  # eq. 3 on the magnitudes
            for e in rows[i]:
                m = b["mag"][e]
                b["mag"][e] = m + gam * (1.0 - m) * (x[i] * x[col[e]]) - kap * m
        return c, 1.0 / (1.0 + math.sqrt(dc)), len(hist)

    kc, ka, ks = wp.k_coll, wp.k_away, wp.k_sight
    pen_prev = [ka * away(r) + ks * outsight(r) for r in range(R)]
    A, moved, path = [0.0] * R, [0] * R, [list(pos)]
    for _ in range(wp.steps):
        decided = []
        for r in range(R):
            c, act, _ = think(brains[r], sense(r))
            u = brains[r]["u"][c]
            decided.append((c, act, max(range(9), key=lambda a: (u[a], -a))))
        colls = []
        for r in range(R):
            dx, dy = MOVES[decided[r][2]]
            tgt = (pos[r][0] + dx, pos[r][1] + dy)
            coll = False
            if (dx, dy) == (0, 0):
                pass
            elif not (0 <= tgt[0] < wp.width and 0 <= tgt[1] < wp.height) or tgt in obs_cells:
                coll = True
            elif cheb_rect(tgt, (tx, ty), tsize) == 0:
                pass
            elif tgt in pos:
                coll = True
            else:
                pos[r] = tgt
                moved[r] += 1
            colls.append(coll)
        for r in range(R):
            p = kc * colls[r] + ka * away(r) + ks * outsight(r)
            A[r] += p
            s = (pen_prev[r] - p) / (kc + ka + ks)
            c, act, a = decided[r]
            u = brains[r]["u"][c]
            u[a] += orate * act * s * ((1.0 - u[a]) if s >= 0.0 else u[a])
            pen_prev[r] = p
        path.append(list(pos))
    F = [
        (wp.bucket - A[r]) * (wp.k_s * min(moved[r], wp.s_saturation * wp.steps))
        - wp.k_d * cheb_rect(pos[r], (tx, ty), tsize)
        for r in range(R)
    ]
    w0 = [sg * m for sg, m in zip(sign, brains[0]["mag"])]
    return {"positions": np.array(path), "robot_fitness": np.array(F), "weights0": np.array(w0)}


def sum_seq(terms: Any) -> float:
    s = 0.0
    for t in terms:
        s += t
    return s

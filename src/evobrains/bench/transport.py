"""Throughput of the transport team kernel: robot-steps per second.

``run()`` times, in one process and one run, (a) the production kernel
(:func:`evobrains.worlds.transport.brain_rollout.evaluate_kernel`: sparse CSR recurrent
weights, preallocated state, ``prange`` over (team, episode) pairs) and (b) a plain numba
baseline of the same work: the same rollout with the recurrent weights as a dense masked
84 x 84 matrix updated by array expressions, on one thread. Both do the same episodes;
report the ratio, since other users share the CPUs.
"""

from __future__ import annotations

import json as _json
import platform
import time
from typing import Any

import numba as nb
import numpy as np

from ..brains.multinet import MultinetParams
from ..kernels.rng import splitmix_state
from ..worlds.transport import TransportParams, TransportProblem
from ..worlds.transport import physics as K

__all__ = ["run"]


@nb.njit(cache=True)
def _dense_think(inp, v, wmat, mask, sgn, xi, eta, zeta, x, som, hmat, scal, max_it, settle):  # noqa: ANN001, ANN201
    k, alpha, theta, eps = scal[0], scal[1], scal[2], scal[3]
    vi = (v @ inp) * scal[6]
    prev, same, it, bd, best = -1, 0, 0, np.inf, 0
    while it < max_it:
        xi[:] = k * xi + vi
        eta[:] = k * eta + wmat @ x
        zeta[:] = k * zeta - alpha * x
        x[:] = 1.0 / (1.0 + np.exp(-(xi + eta + zeta - theta) / eps))
        d = ((som - x) ** 2).sum(axis=1)
        c = int(np.argmin(d))
        som += scal[9] * hmat[c][:, None] * (x - som)
        it += 1
        same = same + 1 if c == prev else 1
        prev, best, bd = c, c, d[c]
        if same >= settle:
            break
    mag = np.abs(wmat)
    mag = mag + scal[7] * (1.0 - mag) * np.outer(x, x) - scal[8] * mag
    wmat[:] = sgn * mag * mask
    return best, 1.0 / (1.0 + np.sqrt(bd)), it


@nb.njit(cache=True)
def _dense_rollout(scal, u0, seed, tc, wmat0, mask, sgn, v, som0, hmat):  # noqa: ANN001, ANN201
    R, T = tc.n_robots, tc.steps
    st = splitmix_state(seed)
    pos = np.empty((R, 2), dtype=np.int64)
    obs = np.empty((tc.n_obstacles, 2), dtype=np.int64)
    tx, ty = K.make_layout(st, tc, pos, obs)
    n = v.shape[0]
    w = [wmat0.copy() for _ in range(R)]
    soms = [som0.copy() for _ in range(R)]
    us = [u0.copy() for _ in range(R)]
    tr = [np.zeros(n) for _ in range(4 * R)]
    inp = np.empty(K.N_SENSORS)
    moves = np.zeros(R, dtype=np.int64)
    fit = 0.0
    for _ in range(T):
        for r in range(R):
            K.sense(r, pos, tx, ty, obs, tc, inp)
            c, a, it = _dense_think(
                inp,
                v,
                w[r],
                mask,
                sgn,
                tr[4 * r],
                tr[4 * r + 1],
                tr[4 * r + 2],
                tr[4 * r + 3],
                soms[r],
                hmat,
                scal,
                tc.max_iterations,
                tc.settle_iterations,
            )
            moves[r] = int(np.argmax(us[r][c]))
        for r in range(R):
            m, coll = K.try_move(r, moves[r], pos, tx, ty, obs, tc)
            fit += m - coll
    return fit


def _dense_batch(scal, u0, seeds, tc, wmat0, mask, sgn, v, som0, hmat):  # noqa: ANN001, ANN202
    out = np.zeros(seeds.shape)
    for i in range(seeds.shape[0]):
        for k in range(seeds.shape[1]):
            out[i, k] = _dense_rollout(
                scal[i], u0[i], seeds[i, k], tc, wmat0, mask, sgn, v, som0, hmat
            )
    return out


def run(json: bool = False, quick: bool = False) -> dict[str, Any]:
    """Robot-steps/s of the team kernel and of the dense baseline, and their ratio."""
    from ..brains.multinet import decode_genomes

    n_teams, episodes = (8, 2) if quick else (32, 4)
    world, brain = TransportParams(), MultinetParams()
    p = TransportProblem(world, brain)
    g = p.layout.random(np.random.default_rng(0), n_teams)
    seeds = np.arange(n_teams * episodes, dtype=np.uint64).reshape(n_teams, episodes)
    scal, u0 = decode_genomes(g, brain, p.layout)
    t = p.topology
    n = brain.n_neurons
    post = np.repeat(np.arange(n), np.diff(t.rowptr))
    mask = np.zeros((n, n))
    mask[post, t.col] = 1.0
    sgn = np.where(t.inhibitory[None, :], -1.0, 1.0)
    wmag = np.zeros((n, n))
    wmag[post, t.col] = t.mag
    steps = n_teams * episodes * world.n_robots * world.steps

    def fast() -> None:
        p.episode_stats(g, seeds)

    def base() -> None:
        for i in range(n_teams):  # genome scales differ per team: scale the dense matrix
            wm = sgn * wmag * np.where(sgn > 0, scal[i, 4], scal[i, 5])
            _dense_batch(
                scal[i : i + 1],
                u0[i : i + 1],
                seeds[i : i + 1],
                p.consts,
                wm,
                mask,
                sgn,
                t.v,
                t.som0,
                t.hmat,
            )

    out: dict[str, Any] = {
        "robot_steps": steps,
        "threads": nb.get_num_threads(),
        "machine": platform.processor() or platform.machine(),
    }
    for name, fn in (("multinet_kernel", fast), ("dense_baseline", base)):
        fn()  # compile / warm up
        times = []
        for _ in range(1 if quick else 3):
            t0 = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t0)
        out[name] = {"robot_steps_per_s": steps / min(times), "best_s": min(times)}
    out["ratio"] = (
        out["multinet_kernel"]["robot_steps_per_s"] / out["dense_baseline"]["robot_steps_per_s"]
    )
    if json:
        print(_json.dumps(out, indent=2))
    else:
        print(
            f"transport team kernel: {out['multinet_kernel']['robot_steps_per_s']:,.0f} "
            f"robot-steps/s; dense baseline {out['dense_baseline']['robot_steps_per_s']:,.0f}; "
            f"ratio {out['ratio']:.1f}x ({out['threads']} threads)"
        )
    return out

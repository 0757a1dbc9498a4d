"""The transport world's brain rollout: one team of multinet robots over one episode.

One rollout function serves evaluation (no recording) and traces (recording): the record
arrays have length 0 when not asked for. Every (individual, episode) pair is independent
and writes only its own output row, so :func:`evaluate_kernel` gives bit-identical results
with any number of threads. The world's own steps are those of :mod:`.physics`.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ...brains.multinet import S_OUT, S_WEXC, S_WINH, cognitron_update, think
from ...kernels.rng import splitmix_state
from .physics import (
    N_SENSORS,
    N_STATS,
    ST_AWAY,
    ST_COLL,
    ST_DIST,
    ST_FITNESS,
    ST_GOAL,
    ST_ITERS,
    ST_MOVED,
    ST_PENALTY,
    ST_SETTLED,
    ST_SIGHT,
    TransportConsts,
    away_flag,
    goal_distance,
    make_layout,
    move_team,
    outsight_flag,
    robot_fitness,
    robot_penalty,
    sense,
)

__all__ = ["rollout", "evaluate_kernel"]


@nb.njit(cache=True)
def rollout(
    scal: np.ndarray,
    u0: np.ndarray,
    seed: np.uint64,
    tc: TransportConsts,
    rowptr: np.ndarray,
    col: np.ndarray,
    sign: np.ndarray,
    mag0: np.ndarray,
    v: np.ndarray,
    som0: np.ndarray,
    hmat: np.ndarray,
    stats: np.ndarray,
    rec_pos: np.ndarray,
    rec_table: np.ndarray,
    rec_pen: np.ndarray,
    rec_move: np.ndarray,
    rec_win: np.ndarray,
    rec_iter: np.ndarray,
    rec_x: np.ndarray,
    rec_sw: np.ndarray,
    rec_f: np.ndarray,
    rec_obs: np.ndarray,
) -> None:
    """One episode of one team (a brain cloned into every robot); fills ``stats`` (N_STATS,)
    and, when ``rec_pos`` has rows, the record arrays (robot 0 for the RNN records)."""
    record = rec_pos.shape[0] > 0
    R, T = tc.n_robots, tc.steps
    max_it, settle = tc.max_iterations, tc.settle_iterations
    st = splitmix_state(seed)
    pos = np.empty((R, 2), dtype=np.int64)
    obs = np.empty((tc.n_obstacles, 2), dtype=np.int64)
    tx, ty = make_layout(st, tc, pos, obs)
    goal_x, goal_y = tx, ty + tc.goal_distance
    # -- one brain per robot, all cloned from the same genome --------------------------------
    n, E, n_som = v.shape[0], col.shape[0], som0.shape[0]
    mag = np.empty((R, E))
    w = np.empty((R, E))
    for e in range(E):
        m = mag0[e] * (scal[S_WEXC] if sign[e] > 0 else scal[S_WINH])
        for r in range(R):
            mag[r, e] = m
            w[r, e] = sign[e] * m
    xi = np.zeros((R, n))
    eta = np.zeros((R, n))
    zeta = np.zeros((R, n))
    x = np.zeros((R, n))
    som = np.empty((R, n_som, n))
    u = np.empty((R, n_som, 9))
    for r in range(R):
        som[r] = som0
        u[r] = u0
    xnew, vi = np.empty(n), np.empty(n)
    hist_w, hist_d = np.empty(settle, dtype=np.int64), np.empty(settle)
    no_rec = np.empty(0, dtype=np.int64)
    inp = np.empty(N_SENSORS)
    win = np.empty(R, dtype=np.int64)
    act = np.empty(R)
    moves = np.empty(R, dtype=np.int64)
    moved_now = np.zeros(R, dtype=np.bool_)
    coll_now = np.zeros(R, dtype=np.bool_)
    pushed = np.zeros(R, dtype=np.bool_)
    n_coll = np.zeros(R)
    n_away = np.zeros(R)
    n_sight = np.zeros(R)
    n_moved = np.zeros(R)
    bucket_a = np.zeros(R)
    pen_prev = np.zeros(R)
    kc, ka, ks = tc.k_coll, tc.k_away, tc.k_sight
    pmax = kc + ka + ks
    n_settled, n_inputs, n_iters = 0.0, 0.0, 0.0
    for r in range(R):  # the penalty before the first move (no collision yet)
        pen_prev[r] = away_flag(r, pos, tc) * ka + outsight_flag(r, pos, tx, ty, tc) * ks
    if record:
        rec_pos[0] = pos
        rec_table[0, 0], rec_table[0, 1] = tx, ty
        rec_obs[:] = obs
    for t in range(T):
        # 1. every robot senses the same snapshot and decides
        for r in range(R):
            sense(r, pos, tx, ty, obs, tc, inp)
            rw = rec_sw[t] if (record and r == 0) else no_rec
            c, a_c, it, ok = think(
                inp,
                v,
                rowptr,
                col,
                sign,
                mag[r],
                w[r],
                xi[r],
                eta[r],
                zeta[r],
                x[r],
                xnew,
                vi,
                som[r],
                hmat,
                scal,
                max_it,
                settle,
                hist_w,
                hist_d,
                rw,
                True,
            )
            win[r], act[r] = c, a_c
            best = 0
            for q in range(1, 9):
                if u[r, c, q] > u[r, c, best]:
                    best = q
            moves[r] = best
            n_inputs += 1.0
            n_iters += it
            if ok:
                n_settled += 1.0
            if record:
                rec_win[t, r], rec_iter[t, r], rec_move[t, r] = c, it, best
                if r == 0:
                    rec_x[t] = x[0]
        # 2. carrying phase (option), then the robots move one after another
        tx, ty = move_team(moves, pos, tx, ty, obs, tc, moved_now, coll_now, pushed)
        for r in range(R):
            n_coll[r] += coll_now[r]
            n_moved[r] += moved_now[r]
        # 3. penalties of eq. 7, and the reinforcement s of the output layer: the normalised
        #    fall of this robot's penalty since its previous move, in [-1, 1]
        for r in range(R):
            aw, os_, p = robot_penalty(r, pos, tx, ty, tc, coll_now[r])
            n_away[r] += aw
            n_sight[r] += os_
            bucket_a[r] += p
            s = (pen_prev[r] - p) / pmax if pmax > 0.0 else 0.0
            cognitron_update(u[r], win[r], moves[r], act[r], s, scal[S_OUT])
            pen_prev[r] = p
            if record:
                rec_pen[t, r, 0], rec_pen[t, r, 1], rec_pen[t, r, 2] = coll_now[r], aw, os_
        if record:
            rec_pos[t + 1] = pos
            rec_table[t + 1, 0], rec_table[t + 1, 1] = tx, ty
    # -- fitness per robot (eq. 8-10) -------------------------------------------------------
    goal_d = goal_distance(tx, ty, goal_x, goal_y, tc)
    fsum, dsum = 0.0, 0.0
    for r in range(R):
        f, d = robot_fitness(r, pos, tx, ty, tc, bucket_a[r], n_moved[r], goal_d)
        fsum += f
        dsum += d
        if record:
            rec_f[r] = f
    stats[ST_FITNESS] = fsum / R
    stats[ST_DIST] = dsum / R
    stats[ST_COLL] = n_coll.sum() / R
    stats[ST_SIGHT] = n_sight.sum() / R
    stats[ST_AWAY] = n_away.sum() / R
    stats[ST_MOVED] = n_moved.sum() / R
    stats[ST_SETTLED] = n_settled / max(n_inputs, 1.0)
    stats[ST_ITERS] = n_iters / max(n_inputs, 1.0)
    stats[ST_GOAL] = goal_d
    stats[ST_PENALTY] = bucket_a.sum() / R


@nb.njit(cache=True, parallel=True)
def evaluate_kernel(
    scal: np.ndarray,
    u0: np.ndarray,
    seeds: np.ndarray,
    tc: TransportConsts,
    rowptr: np.ndarray,
    col: np.ndarray,
    sign: np.ndarray,
    mag0: np.ndarray,
    v: np.ndarray,
    som0: np.ndarray,
    hmat: np.ndarray,
) -> np.ndarray:
    """(N, K, N_STATS) episode statistics for N genomes x K episode seeds, in parallel over
    the N*K (team, episode) pairs."""
    N, K = seeds.shape
    out = np.zeros((N, K, N_STATS))
    R, n = tc.n_robots, v.shape[0]
    for job in nb.prange(N * K):
        i, k = job // K, job % K
        rollout(
            scal[i],
            u0[i],
            seeds[i, k],
            tc,
            rowptr,
            col,
            sign,
            mag0,
            v,
            som0,
            hmat,
            out[i, k],
            np.empty((0, R, 2), dtype=np.int64),
            np.empty((0, 2), dtype=np.int64),
            np.empty((0, R, 3), dtype=np.int64),
            np.empty((0, R), dtype=np.int64),
            np.empty((0, R), dtype=np.int64),
            np.empty((0, R), dtype=np.int64),
            np.empty((0, n)),
            np.empty((0, tc.max_iterations), dtype=np.int64),
            np.empty(0),
            np.empty((0, 2), dtype=np.int64),
        )
    return out

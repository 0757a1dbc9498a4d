"""Compiled kernels of the transport world: layout, detectors, moves, penalties, rollout.

One rollout function serves evaluation (no recording) and traces (recording): the record
arrays have length 0 when not asked for. Every (individual, episode) pair is independent
and writes only its own output row, so ``evaluate_kernel`` gives bit-identical results with
any number of threads.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..brains.multinet import S_OUT, S_WEXC, S_WINH, cognitron_update, think
from ._transport_rng import randint, rng_state

# -- indices of the packed world parameters (built by TransportProblem) --------------------
(
    I_W,
    I_H,
    I_R,
    I_T,
    I_START_ROWS,
    I_START_W,
    I_TAB_W,
    I_TAB_H,
    I_GAP,
    I_NOBS,
    I_OBS,
    I_SENSE,
    I_SIGHT,
    I_AWAY,
    I_CARRY,
    I_CARRY_N,
    I_GOAL,
    I_MAXIT,
    I_SETTLE,
) = range(19)
N_WI = 19
F_BUCKET, F_KCOLL, F_KAWAY, F_KSIGHT, F_KS, F_KD, F_KGOAL = range(7)
N_WF = 7

# stats per (individual, episode), means over the team's robots
(
    ST_FITNESS,
    ST_DIST,
    ST_COLL,
    ST_SIGHT,
    ST_AWAY,
    ST_MOVED,
    ST_SETTLED,
    ST_ITERS,
    ST_GOAL,
    ST_PENALTY,
) = range(10)
N_STATS = 10
STAT_NAMES = (
    "fitness",
    "final_distance",
    "collisions",
    "out_of_sight",
    "away",
    "steps_moved",
    "settled_fraction",
    "iterations",
    "table_goal_distance",
    "penalty",
)

# moves 0..7: E, NE, N, NW, W, SW, S, SE; 8 = stay. Detector sectors use the same order.
DX = np.array([1, 1, 0, -1, -1, -1, 0, 1, 0], dtype=np.int64)
DY = np.array([0, 1, 1, 1, 0, -1, -1, -1, 0], dtype=np.int64)
_TAN22 = 0.41421356237309503  # tan(22.5 deg): sector boundaries (never hit by grid points)
N_SENSORS = 24  # 3 kinds (table, colleagues, obstacles) x 8 sectors


@nb.njit(cache=True)
def sector(dx: int, dy: int) -> int:
    """The 45-degree sector (0 = east, counter-clockwise) of a non-zero offset."""
    ax, ay = abs(dx), abs(dy)
    if ay < _TAN22 * ax:
        return 0 if dx > 0 else 4
    if ax < _TAN22 * ay:
        return 2 if dy > 0 else 6
    if dx > 0:
        return 1 if dy > 0 else 7
    return 3 if dy > 0 else 5


@nb.njit(cache=True)
def rect_distance(px: int, py: int, x0: int, y0: int, w: int, h: int) -> int:
    """Chebyshev distance from a cell to the nearest cell of a rectangle (0 inside)."""
    dx = max(x0 - px, 0, px - (x0 + w - 1))
    dy = max(y0 - py, 0, py - (y0 + h - 1))
    return max(dx, dy)


@nb.njit(cache=True)
def make_layout(state: np.ndarray, wi: np.ndarray, pos: np.ndarray, obs: np.ndarray) -> tuple:
    """Robots in a start box at the bottom, the table ``gap`` rows above, obstacles between.

    Fills ``pos`` (R, 2) and ``obs`` (n_obs, 2) (lower-left corners); returns the table's
    lower-left corner (x0, y0).
    """
    W, R, sw, sr = wi[I_W], wi[I_R], wi[I_START_W], wi[I_START_ROWS]
    tw, osz = wi[I_TAB_W], wi[I_OBS]
    sx = randint(state, W - sw + 1)
    ncell = sw * sr
    cells = np.arange(ncell)
    for i in range(R):  # partial Fisher-Yates: R distinct cells of the box
        j = i + randint(state, ncell - i)
        cells[i], cells[j] = cells[j], cells[i]
        pos[i, 0] = sx + cells[i] % sw
        pos[i, 1] = cells[i] // sw
    ty = sr + wi[I_GAP]
    tx = randint(state, W - tw + 1)
    # obstacles: rows strictly between the start box and the table, columns spanning both
    lo_x = min(sx, tx)
    hi_x = max(sx + sw, tx + tw) - osz
    lo_y = sr + 1
    ny = ty - osz - lo_y  # >= 1 by the params check
    for k in range(obs.shape[0]):
        for _ in range(50):  # avoid overlaps when there is room; accept one otherwise
            ox = lo_x + randint(state, hi_x - lo_x + 1)
            oy = lo_y + randint(state, ny)
            ok = True
            for q in range(k):
                if abs(obs[q, 0] - ox) < osz and abs(obs[q, 1] - oy) < osz:
                    ok = False
            if ok:
                break
        obs[k, 0] = ox
        obs[k, 1] = oy
    return tx, ty


@nb.njit(cache=True)
def sense(
    r: int,
    pos: np.ndarray,
    tx: int,
    ty: int,
    obs: np.ndarray,
    wi: np.ndarray,
    out: np.ndarray,
) -> None:
    """Detectors: out[kind*8 + sector] = (range + 1 - d) / range of the nearest object of that
    kind in that sector (d = Chebyshev distance, 1 = adjacent), 0 beyond range."""
    for i in range(out.shape[0]):
        out[i] = 0.0
    px, py = pos[r, 0], pos[r, 1]
    rng_t, rng_o = wi[I_SIGHT], wi[I_SENSE]
    for cx in range(tx, tx + wi[I_TAB_W]):
        for cy in range(ty, ty + wi[I_TAB_H]):
            d = max(abs(cx - px), abs(cy - py))
            if d <= rng_t:
                s = sector(cx - px, cy - py)
                out[s] = max(out[s], (rng_t + 1 - d) / rng_t)
    for q in range(pos.shape[0]):
        if q == r:
            continue
        d = max(abs(pos[q, 0] - px), abs(pos[q, 1] - py))
        if d <= rng_o:
            s = 8 + sector(pos[q, 0] - px, pos[q, 1] - py)
            out[s] = max(out[s], (rng_o + 1 - d) / rng_o)
    osz = wi[I_OBS]
    for k in range(obs.shape[0]):
        for cx in range(obs[k, 0], obs[k, 0] + osz):
            for cy in range(obs[k, 1], obs[k, 1] + osz):
                d = max(abs(cx - px), abs(cy - py))
                if d <= rng_o:
                    s = 16 + sector(cx - px, cy - py)
                    out[s] = max(out[s], (rng_o + 1 - d) / rng_o)


@nb.njit(cache=True)
def in_obstacle(x: int, y: int, obs: np.ndarray, osz: int) -> bool:
    for k in range(obs.shape[0]):
        if obs[k, 0] <= x < obs[k, 0] + osz and obs[k, 1] <= y < obs[k, 1] + osz:
            return True
    return False


@nb.njit(cache=True)
def occupant(x: int, y: int, pos: np.ndarray) -> int:
    for q in range(pos.shape[0]):
        if pos[q, 0] == x and pos[q, 1] == y:
            return q
    return -1


@nb.njit(cache=True)
def try_move(r: int, a: int, pos: np.ndarray, tx: int, ty: int, obs: np.ndarray, wi: np.ndarray):  # noqa: ANN201
    """Move robot r by action a. Returns (moved, collided): walls, obstacles and colleagues
    are collisions (the robot stays); the table blocks without a penalty."""
    if a == 8:
        return False, False
    nx, ny = pos[r, 0] + DX[a], pos[r, 1] + DY[a]
    if nx < 0 or ny < 0 or nx >= wi[I_W] or ny >= wi[I_H]:
        return False, True
    if in_obstacle(nx, ny, obs, wi[I_OBS]):
        return False, True
    if rect_distance(nx, ny, tx, ty, wi[I_TAB_W], wi[I_TAB_H]) == 0:
        return False, False
    if occupant(nx, ny, pos) >= 0:
        return False, True
    pos[r, 0], pos[r, 1] = nx, ny
    return True, False


@nb.njit(cache=True)
def push_table(
    moves: np.ndarray,
    pos: np.ndarray,
    tx: int,
    ty: int,
    obs: np.ndarray,
    wi: np.ndarray,
    pushed: np.ndarray,
    moved: np.ndarray,
):  # noqa: ANN201
    """Carrying phase: the table moves one cell in direction d when at least ``carry_robots``
    robots try to move into it along d and its new cells are free; those pushers follow.
    Returns the table's new corner."""
    tw, th = wi[I_TAB_W], wi[I_TAB_H]
    cnt = np.zeros(8, dtype=np.int64)
    for r in range(pos.shape[0]):
        pushed[r] = False
        a = moves[r]
        if a < 8 and rect_distance(pos[r, 0] + DX[a], pos[r, 1] + DY[a], tx, ty, tw, th) == 0:
            cnt[a] += 1
    d = 0
    for a in range(1, 8):
        if cnt[a] > cnt[d]:
            d = a
    if cnt[d] < wi[I_CARRY_N]:
        return tx, ty
    nx0, ny0 = tx + DX[d], ty + DY[d]
    if nx0 < 0 or ny0 < 0 or nx0 + tw > wi[I_W] or ny0 + th > wi[I_H]:
        return tx, ty
    for cx in range(nx0, nx0 + tw):
        for cy in range(ny0, ny0 + th):
            if in_obstacle(cx, cy, obs, wi[I_OBS]) or occupant(cx, cy, pos) >= 0:
                return tx, ty
    for r in range(pos.shape[0]):
        a = moves[r]
        if a == d and rect_distance(pos[r, 0] + DX[a], pos[r, 1] + DY[a], tx, ty, tw, th) == 0:
            pushed[r] = True
            m, _ = try_move(r, a, pos, nx0, ny0, obs, wi)
            moved[r] = m
    return nx0, ny0


@nb.njit(cache=True)
def _away(r: int, pos: np.ndarray, wi: np.ndarray) -> int:
    """1 when the nearest colleague is farther than ``away_range`` (Chebyshev), else 0."""
    best = 1 << 40
    for q in range(pos.shape[0]):
        if q != r:
            best = min(best, max(abs(pos[q, 0] - pos[r, 0]), abs(pos[q, 1] - pos[r, 1])))
    return 1 if (pos.shape[0] > 1 and best > wi[I_AWAY]) else 0


@nb.njit(cache=True)
def _outsight(r: int, pos: np.ndarray, tx: int, ty: int, wi: np.ndarray) -> int:
    """1 when the table is beyond the table detector's range, else 0."""
    d = rect_distance(pos[r, 0], pos[r, 1], tx, ty, wi[I_TAB_W], wi[I_TAB_H])
    return 1 if d > wi[I_SIGHT] else 0


@nb.njit(cache=True)
def move_team(
    moves: np.ndarray,
    pos: np.ndarray,
    tx: int,
    ty: int,
    obs: np.ndarray,
    wi: np.ndarray,
    moved: np.ndarray,
    coll: np.ndarray,
    pushed: np.ndarray,
) -> tuple:
    """One move of the team (sec. 4): in carry mode the table is pushed first; then the robots
    move one after another in index order. Fills ``moved``, ``coll``, ``pushed`` (R,) bool;
    returns the table's corner."""
    for r in range(pos.shape[0]):
        moved[r] = False
        pushed[r] = False
    if wi[I_CARRY]:
        tx, ty = push_table(moves, pos, tx, ty, obs, wi, pushed, moved)
    for r in range(pos.shape[0]):
        c = False
        if not pushed[r]:
            moved[r], c = try_move(r, moves[r], pos, tx, ty, obs, wi)
        coll[r] = c
    return tx, ty


@nb.njit(cache=True)
def robot_penalty(r: int, pos: np.ndarray, tx: int, ty: int, wi: np.ndarray, wf: np.ndarray,
                  coll: bool) -> tuple:  # fmt: skip
    """(away, out of sight, penalty) of robot r after a move (eq. 7)."""
    aw = _away(r, pos, wi)
    os_ = _outsight(r, pos, tx, ty, wi)
    p = wf[F_KCOLL] * coll + wf[F_KAWAY] * aw + wf[F_KSIGHT] * os_
    return aw, os_, p


@nb.njit(cache=True)
def goal_distance(tx: int, ty: int, gx: int, gy: int, wi: np.ndarray) -> float:
    """Carry mode: the table's Chebyshev distance to its goal; else 0."""
    return float(max(abs(tx - gx), abs(ty - gy))) if wi[I_CARRY] else 0.0


@nb.njit(cache=True)
def robot_fitness(r: int, pos: np.ndarray, tx: int, ty: int, wi: np.ndarray, wf: np.ndarray,
                  penalty: float, n_moved: float, goal_d: float) -> tuple:  # fmt: skip
    """(F, D) of robot r (eq. 8-10): F = (bucket - A) x k_s S - k_d D (- k_goal goal_d)."""
    d = float(rect_distance(pos[r, 0], pos[r, 1], tx, ty, wi[I_TAB_W], wi[I_TAB_H]))
    f = (wf[F_BUCKET] - penalty) * (wf[F_KS] * n_moved) - wf[F_KD] * d
    f -= wf[F_KGOAL] * goal_d
    return f, d


@nb.njit(cache=True)
def rollout(
    scal: np.ndarray,
    u0: np.ndarray,
    seed: np.uint64,
    wi: np.ndarray,
    wf: np.ndarray,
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
    R, T = wi[I_R], wi[I_T]
    max_it, settle = wi[I_MAXIT], wi[I_SETTLE]
    st = rng_state(seed)
    pos = np.empty((R, 2), dtype=np.int64)
    obs = np.empty((wi[I_NOBS], 2), dtype=np.int64)
    tx, ty = make_layout(st, wi, pos, obs)
    goal_x, goal_y = tx, ty + wi[I_GOAL]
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
    kc, ka, ks = wf[F_KCOLL], wf[F_KAWAY], wf[F_KSIGHT]
    pmax = kc + ka + ks
    n_settled, n_inputs, n_iters = 0.0, 0.0, 0.0
    for r in range(R):  # the penalty before the first move (no collision yet)
        pen_prev[r] = _away(r, pos, wi) * ka + _outsight(r, pos, tx, ty, wi) * ks
    if record:
        rec_pos[0] = pos
        rec_table[0, 0], rec_table[0, 1] = tx, ty
        rec_obs[:] = obs
    for t in range(T):
        # 1. every robot senses the same snapshot and decides
        for r in range(R):
            sense(r, pos, tx, ty, obs, wi, inp)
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
        tx, ty = move_team(moves, pos, tx, ty, obs, wi, moved_now, coll_now, pushed)
        for r in range(R):
            n_coll[r] += coll_now[r]
            n_moved[r] += moved_now[r]
        # 3. penalties of eq. 7, and the reinforcement s of the output layer: the normalised
        #    fall of this robot's penalty since its previous move, in [-1, 1]
        for r in range(R):
            aw, os_, p = robot_penalty(r, pos, tx, ty, wi, wf, coll_now[r])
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
    goal_d = goal_distance(tx, ty, goal_x, goal_y, wi)
    fsum, dsum = 0.0, 0.0
    for r in range(R):
        f, d = robot_fitness(r, pos, tx, ty, wi, wf, bucket_a[r], n_moved[r], goal_d)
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
    wi: np.ndarray,
    wf: np.ndarray,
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
    R, n = wi[I_R], v.shape[0]
    for job in nb.prange(N * K):
        i, k = job // K, job % K
        rollout(
            scal[i],
            u0[i],
            seeds[i, k],
            wi,
            wf,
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
            np.empty((0, wi[I_MAXIT]), dtype=np.int64),
            np.empty(0),
            np.empty((0, 2), dtype=np.int64),
        )
    return out


# -- the world without brains, one move at a time (evobrains.interop's TransportEnv) ---------
@nb.njit(cache=True)
def team_reset(seed: np.uint64, wi: np.ndarray, pos: np.ndarray, obs: np.ndarray,
               table: np.ndarray) -> None:  # fmt: skip
    """The layout of episode ``seed`` (the rollout's): fills ``pos`` (R, 2), ``obs``
    (n_obs, 2) and ``table`` (4,) = (x0, y0, goal x, goal y)."""
    tx, ty = make_layout(rng_state(seed), wi, pos, obs)
    table[0], table[1], table[2], table[3] = tx, ty, tx, ty + wi[I_GOAL]


@nb.njit(cache=True)
def team_sense(pos: np.ndarray, table: np.ndarray, obs: np.ndarray, wi: np.ndarray,
               out: np.ndarray) -> None:  # fmt: skip
    """``out`` (R, 24): every robot's detectors on the same snapshot."""
    for r in range(pos.shape[0]):
        sense(r, pos, table[0], table[1], obs, wi, out[r])


@nb.njit(cache=True)
def team_step(
    moves: np.ndarray,
    pos: np.ndarray,
    table: np.ndarray,
    obs: np.ndarray,
    wi: np.ndarray,
    wf: np.ndarray,
    flags: np.ndarray,
    pen: np.ndarray,
    acc: np.ndarray,
    fitness: np.ndarray,
    out: np.ndarray,
) -> None:
    """One move of the team with ``moves`` (R,) in 0..8, as the rollout makes it.

    ``flags`` (3, R) bool scratch (moved, collided, pushed); ``pen`` (R, 3) int64 gets the
    move's (collision, away, out of sight); ``acc`` (2, R) float64 accumulates (penalty A,
    steps moved S); ``fitness`` (R,) gets each robot's F as if the episode ended
    now (eq. 10); ``out`` (R, 24) the next observations.
    """
    tx, ty = move_team(moves, pos, table[0], table[1], obs, wi, flags[0], flags[1], flags[2])
    table[0], table[1] = tx, ty
    goal_d = goal_distance(tx, ty, table[2], table[3], wi)
    for r in range(pos.shape[0]):
        aw, os_, p = robot_penalty(r, pos, tx, ty, wi, wf, flags[1, r])
        pen[r, 0], pen[r, 1], pen[r, 2] = flags[1, r], aw, os_
        acc[0, r] += p
        acc[1, r] += flags[0, r]
    for r in range(pos.shape[0]):
        fitness[r] = robot_fitness(r, pos, tx, ty, wi, wf, acc[0, r], acc[1, r], goal_d)[0]
    team_sense(pos, table, obs, wi, out)

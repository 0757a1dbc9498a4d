"""The compiled transport world: its constants, layout, detectors, moves and penalties.

One world, written once: the @njit functions here are the grid physics of one team, called
by two drivers, the brain rollout of :mod:`.brain_rollout` (evolution's hot path) and
:func:`team_reset` / :func:`team_sense` / :func:`team_step` (one move at a time, with the
moves given from outside: ``evobrains.interop``'s ``TransportEnv``). Both make the same calls
in the same order. :mod:`.reference` is the readable pure-Python twin; tests require
exact agreement.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from ...kernels.rng import splitmix_randint, splitmix_state


class TransportConsts(NamedTuple):
    """Everything the kernels read from TransportParams (and two MultinetParams fields)."""

    width: int  # grid width, cells
    height: int  # grid height, cells
    n_robots: int  # robots in the team
    steps: int  # moves per episode
    start_rows: int  # rows of the start box, cells
    start_width: int  # width of the start box, cells
    table_width: int  # cells
    table_height: int  # cells
    table_gap: int  # rows between the start box and the table, cells
    n_obstacles: int  # obstacles between the robots and the table
    obstacle_size: int  # side of a square obstacle, cells
    sensor_range: int  # colleague and obstacle detectors' range, cells
    sight_range: int  # table detector's range (sight), cells
    away_range: int  # 'too far' from the nearest colleague, cells
    carry: int  # 1: carrying phase (robots push the table to a goal), 0: off
    carry_robots: int  # carry: pushers needed to move the table
    goal_distance: int  # carry: goal rows beyond the table, cells
    max_iterations: int  # brain: RNN iterations per input, at most
    settle_iterations: int  # brain: the same SOM winner this many times = settled
    bucket: float  # points each robot starts with (eq. 10)
    k_coll: float  # penalty per collision, points (eq. 7)
    k_away: float  # penalty per move too far from the colleagues, points (eq. 7)
    k_sight: float  # penalty per move with the table out of sight, points (eq. 7)
    k_s: float  # S = k_s x steps moved, per step (eq. 8)
    s_cap: float  # S counts the steps moved up to this many (s_saturation x steps)
    k_d: float  # D = k_d x final distance to the table, per cell (eq. 9)
    k_goal: float  # carry: penalty per cell of table-to-goal distance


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
def make_layout(state: np.ndarray, tc: TransportConsts, pos: np.ndarray, obs: np.ndarray) -> tuple:
    """Robots in a start box at the bottom, the table ``gap`` rows above, obstacles between.

    Fills ``pos`` (R, 2) and ``obs`` (n_obs, 2) (lower-left corners); returns the table's
    lower-left corner (x0, y0).
    """
    W, R, sw, sr = tc.width, tc.n_robots, tc.start_width, tc.start_rows
    tw, osz = tc.table_width, tc.obstacle_size
    sx = splitmix_randint(state, W - sw + 1)
    ncell = sw * sr
    cells = np.arange(ncell)
    for i in range(R):  # partial Fisher-Yates: R distinct cells of the box
        j = i + splitmix_randint(state, ncell - i)
        cells[i], cells[j] = cells[j], cells[i]
        pos[i, 0] = sx + cells[i] % sw
        pos[i, 1] = cells[i] // sw
    ty = sr + tc.table_gap
    tx = splitmix_randint(state, W - tw + 1)
    # obstacles: rows strictly between the start box and the table, columns spanning both
    lo_x = min(sx, tx)
    hi_x = max(sx + sw, tx + tw) - osz
    lo_y = sr + 1
    ny = ty - osz - lo_y  # >= 1 by the params check
    for k in range(obs.shape[0]):
        for _ in range(50):  # avoid overlaps when there is room; accept one otherwise
            ox = lo_x + splitmix_randint(state, hi_x - lo_x + 1)
            oy = lo_y + splitmix_randint(state, ny)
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
    tc: TransportConsts,
    out: np.ndarray,
) -> None:
    """Detectors: out[kind*8 + sector] = (range + 1 - d) / range of the nearest object of that
    kind in that sector (d = Chebyshev distance, 1 = adjacent), 0 beyond range."""
    for i in range(out.shape[0]):
        out[i] = 0.0
    px, py = pos[r, 0], pos[r, 1]
    rng_t, rng_o = tc.sight_range, tc.sensor_range
    for cx in range(tx, tx + tc.table_width):
        for cy in range(ty, ty + tc.table_height):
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
    osz = tc.obstacle_size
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
def try_move(
    r: int, a: int, pos: np.ndarray, tx: int, ty: int, obs: np.ndarray, tc: TransportConsts
) -> tuple:
    """Move robot r by action a. Returns (moved, collided): walls, obstacles and colleagues
    are collisions (the robot stays); the table blocks without a penalty."""
    if a == 8:
        return False, False
    nx, ny = pos[r, 0] + DX[a], pos[r, 1] + DY[a]
    if nx < 0 or ny < 0 or nx >= tc.width or ny >= tc.height:
        return False, True
    if in_obstacle(nx, ny, obs, tc.obstacle_size):
        return False, True
    if rect_distance(nx, ny, tx, ty, tc.table_width, tc.table_height) == 0:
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
    tc: TransportConsts,
    pushed: np.ndarray,
    moved: np.ndarray,
) -> tuple:
    """Carrying phase: the table moves one cell in direction d when at least ``carry_robots``
    robots try to move into it along d and its new cells are free; those pushers follow.
    Returns the table's new corner."""
    tw, th = tc.table_width, tc.table_height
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
    if cnt[d] < tc.carry_robots:
        return tx, ty
    nx0, ny0 = tx + DX[d], ty + DY[d]
    if nx0 < 0 or ny0 < 0 or nx0 + tw > tc.width or ny0 + th > tc.height:
        return tx, ty
    for cx in range(nx0, nx0 + tw):
        for cy in range(ny0, ny0 + th):
            if in_obstacle(cx, cy, obs, tc.obstacle_size) or occupant(cx, cy, pos) >= 0:
                return tx, ty
    for r in range(pos.shape[0]):
        a = moves[r]
        if a == d and rect_distance(pos[r, 0] + DX[a], pos[r, 1] + DY[a], tx, ty, tw, th) == 0:
            pushed[r] = True
            m, _ = try_move(r, a, pos, nx0, ny0, obs, tc)
            moved[r] = m
    return nx0, ny0


@nb.njit(cache=True)
def away_flag(r: int, pos: np.ndarray, tc: TransportConsts) -> int:
    """1 when the nearest colleague is farther than ``away_range`` (Chebyshev), else 0."""
    best = 1 << 40
    for q in range(pos.shape[0]):
        if q != r:
            best = min(best, max(abs(pos[q, 0] - pos[r, 0]), abs(pos[q, 1] - pos[r, 1])))
    return 1 if (pos.shape[0] > 1 and best > tc.away_range) else 0


@nb.njit(cache=True)
def outsight_flag(r: int, pos: np.ndarray, tx: int, ty: int, tc: TransportConsts) -> int:
    """1 when the table is beyond the table detector's range, else 0."""
    d = rect_distance(pos[r, 0], pos[r, 1], tx, ty, tc.table_width, tc.table_height)
    return 1 if d > tc.sight_range else 0


@nb.njit(cache=True)
def move_team(
    moves: np.ndarray,
    pos: np.ndarray,
    tx: int,
    ty: int,
    obs: np.ndarray,
    tc: TransportConsts,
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
    if tc.carry:
        tx, ty = push_table(moves, pos, tx, ty, obs, tc, pushed, moved)
    for r in range(pos.shape[0]):
        c = False
        if not pushed[r]:
            moved[r], c = try_move(r, moves[r], pos, tx, ty, obs, tc)
        coll[r] = c
    return tx, ty


@nb.njit(cache=True)
def robot_penalty(r: int, pos: np.ndarray, tx: int, ty: int, tc: TransportConsts,
                  coll: bool) -> tuple:  # fmt: skip
    """(away, out of sight, penalty) of robot r after a move (eq. 7)."""
    aw = away_flag(r, pos, tc)
    os_ = outsight_flag(r, pos, tx, ty, tc)
    p = tc.k_coll * coll + tc.k_away * aw + tc.k_sight * os_
    return aw, os_, p


@nb.njit(cache=True)
def goal_distance(tx: int, ty: int, gx: int, gy: int, tc: TransportConsts) -> float:
    """Carry mode: the table's Chebyshev distance to its goal; else 0."""
    return float(max(abs(tx - gx), abs(ty - gy))) if tc.carry else 0.0


@nb.njit(cache=True)
def robot_fitness(r: int, pos: np.ndarray, tx: int, ty: int, tc: TransportConsts,
                  penalty: float, n_moved: float, goal_d: float) -> tuple:  # fmt: skip
    """(F, D) of robot r (eq. 8-10): F = (bucket - A) x k_s S - k_d D (- k_goal goal_d),
    S = the steps moved, at most ``s_cap``."""
    d = float(rect_distance(pos[r, 0], pos[r, 1], tx, ty, tc.table_width, tc.table_height))
    f = (tc.bucket - penalty) * (tc.k_s * min(n_moved, tc.s_cap)) - tc.k_d * d
    f -= tc.k_goal * goal_d
    return f, d


# -- the world without brains, one move at a time (evobrains.interop's TransportEnv) ---------
@nb.njit(cache=True)
def team_reset(seed: np.uint64, tc: TransportConsts, pos: np.ndarray, obs: np.ndarray,
               table: np.ndarray) -> None:  # fmt: skip
    """The layout of episode ``seed`` (the rollout's): fills ``pos`` (R, 2), ``obs``
    (n_obs, 2) and ``table`` (4,) = (x0, y0, goal x, goal y)."""
    tx, ty = make_layout(splitmix_state(seed), tc, pos, obs)
    table[0], table[1], table[2], table[3] = tx, ty, tx, ty + tc.goal_distance


@nb.njit(cache=True)
def team_sense(pos: np.ndarray, table: np.ndarray, obs: np.ndarray, tc: TransportConsts,
               out: np.ndarray) -> None:  # fmt: skip
    """``out`` (R, 24): every robot's detectors on the same snapshot."""
    for r in range(pos.shape[0]):
        sense(r, pos, table[0], table[1], obs, tc, out[r])


@nb.njit(cache=True)
def team_step(
    moves: np.ndarray,
    pos: np.ndarray,
    table: np.ndarray,
    obs: np.ndarray,
    tc: TransportConsts,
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
    tx, ty = move_team(moves, pos, table[0], table[1], obs, tc, flags[0], flags[1], flags[2])
    table[0], table[1] = tx, ty
    goal_d = goal_distance(tx, ty, table[2], table[3], tc)
    for r in range(pos.shape[0]):
        aw, os_, p = robot_penalty(r, pos, tx, ty, tc, flags[1, r])
        pen[r, 0], pen[r, 1], pen[r, 2] = flags[1, r], aw, os_
        acc[0, r] += p
        acc[1, r] += flags[0, r]
    for r in range(pos.shape[0]):
        fitness[r] = robot_fitness(r, pos, tx, ty, tc, acc[0, r], acc[1, r], goal_d)[0]
    team_sense(pos, table, obs, tc, out)

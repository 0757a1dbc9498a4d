"""The compiled foraging world's brain rollout, and the visit and memory counts it keeps.

One world, written once. The physics, one agent's start, noise, sensing, wheels, substeps
and heading (:mod:`.physics`), is inlined (``inline="always"``) into two drivers:

* :func:`rollout` / :func:`_run_block`: N agents x T steps with the brain inside, the hot path
  of evolution. Agents are cut into blocks of ``block`` rows; each block's packed brain rows are
  transposed to (P, B), so every weight and every state variable is a contiguous vector over
  agents and LLVM vectorises each loop over ``a`` (AVX-512: 8 agents per instruction). Math is
  the branch-free :mod:`...kernels.fastmath`; choices are selects. Blocks run in parallel
  (``prange``). With the paper's five physics substeps a control step's substeps run
  fused, one agent at a time, its state in registers (:func:`.physics.substep`);
  other substep counts go substep by substep over the block (the same arithmetic).
  An agent's result depends only on its own packed row and seed, never on its block, its lane
  or the thread, so fitness is the same bit for bit with any thread count or chunking.
* :func:`.stepping.world_reset` / :func:`.stepping.world_step` (in their own
  module): one control step of n independent episodes, with
  the actions given from outside (``evobrains.interop``'s ``ForagingEnv`` and
  ``ForagingVectorEnv``). Each episode keeps its own step counter, so episodes may be at
  different times.

Both drivers make the same calls in the same order, so an episode stepped through
:func:`world_step` with the actions a rollout's policy took gives that rollout's rewards bit
for bit. :mod:`.reference` is the readable one-agent version of the same episode; tests
require exact agreement.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ...brains._common import fixed_step, sizes_tag, tag_size
from ...kernels import fastmath as fm
from ...kernels.lanes import share_block, simd_lanes
from ...kernels.stack import stack_zeros_2d
from .physics import (  # re-exported: the kernel's API names them
    FOOD,
    NEST,
    POLICIES,
    SEQUENCE,
    WATER,
    WorldConsts,
    agent_state,
    clip,
    draw_noise,
    end_step_agent,
    layout_phase,
    scripted_wheels,
    sense,
    set_wheels,
    start_agent,
    store_state,
    substep,
    substep_agent,
    target_landmark,
    unit_heading,
    wheels,
)

__all__ = [
    "WorldConsts",
    "rollout",
    "FOOD",
    "WATER",
    "NEST",
    "SEQUENCE",
    "POLICIES",
]


@njit(cache=True, inline="always")
def visit_stats(j: int, goal: int, prev: np.ndarray, last_dest: np.ndarray,
                armed: np.ndarray, st: np.ndarray, a: int) -> None:  # fmt: skip
    """Count one control step's visit ``j`` (-1: none) into ``st[a]``: [in order, out of
    order, nest departures after a first one, those whose destination differs from the
    previous departure's, changes of layout while the goal is food or water, those whose
    first visit after the change is the goal]. Consecutive visits to one landmark are one
    stay, as in ``foraging.nest_alternation``; columns 2-3 give it pooled. ``armed[a]`` is 1
    from such a change to the next visit (:func:`swap_stats` arms it); columns 4-5 give
    ``foraging.swap_first_visit``, whether the controller goes by the colour when the layout
    it may have learnt changes under it."""
    if j < 0:
        return
    if armed[a]:
        armed[a] = 0
        if j == goal:
            st[a, 5] += 1
    if j == goal:
        st[a, 0] += 1
    else:
        st[a, 1] += 1
    if j != prev[a]:
        if prev[a] == NEST:
            if last_dest[a] >= 0:
                st[a, 2] += 1
                if j != last_dest[a]:
                    st[a, 3] += 1
            last_dest[a] = j
        prev[a] = j


N_VISIT_STATS = 6  # the columns of visit_stats; memory_goal_stats fills the rest


@njit(cache=True, inline="always")
def swap_stats(goal: int, armed: np.ndarray, st: np.ndarray, a: int) -> None:
    """At a change of layout (food and water swap): count it when the goal is food or
    water and arm ``armed[a]`` for :func:`visit_stats`; a change while the goal is the nest
    disarms (the first visit then tells nothing of the colours). An armed change that no
    visit follows before the next change counts as missed."""
    armed[a] = 1 if goal != NEST else 0
    if armed[a]:
        st[a, 4] += 1


@njit(cache=True, inline="always")
def memory_goal_stats(M: int, goal: int, m: np.ndarray, st: np.ndarray, a: int) -> None:
    """Count this step's (memory pattern, goal) pair into ``st[a, 6:]``: the pattern is the
    memory units' states read as bits (>= 0.5: 1; unit i is bit i), the goal the landmark the
    sequence asks for while the controller decides; column ``6 + 4 * pattern + goal`` (goal
    3 unused). What the memory holds about the sequence, for descriptors
    (``foraging.memory_information``). ``m``: the memory rows of an LRNN, the hidden rows
    (``M`` = H) of a brain without memory units, whose state (an Elman network's context)
    is its hidden layer."""
    pattern = 0
    for i in range(M):
        pattern += (1 << i) if m[i, a] >= 0.5 else 0
    st[a, N_VISIT_STATS + 4 * pattern + goal] += 1


# -- driver 1: the brain rollout ---------------------------------------------------------------
# the bytes a block's brain rows may take on the thread's stack (...kernels.stack): 256 KB,
# 1,092 agents of an LRNN; an agent's result never depends on its block
STACK_BYTES = 1 << 18


def stack_block(block: int, dims: tuple[int, int, int, int]) -> int:
    """``block``, or fewer agents where its brain rows would pass ``STACK_BYTES``."""
    n_in, n_out, H, M = dims
    rows = n_in + n_out + 2 * H + 2 * M + 1  # x, y, h, m and the scratch of _run_block
    return max(1, min(block, STACK_BYTES // (8 * rows)))


@njit(cache=True, error_model="numpy")
def _run_block(
    packed: np.ndarray,
    seeds: np.ndarray,
    lm: np.ndarray,
    w: WorldConsts,
    off: np.ndarray,
    sizes: tuple,
    fit: np.ndarray,
    rec: bool,
    tr_f: np.ndarray,
    tr_i: np.ndarray,
    acts: np.ndarray,
    st: np.ndarray,
) -> None:
    n_in, n_out = tag_size(sizes[0]), tag_size(sizes[1])
    H, M = tag_size(sizes[2]), tag_size(sizes[3])
    n = packed.shape[0]
    W = np.ascontiguousarray(packed.T)  # (P, n): one vector over agents per weight
    px, py, hc, hs = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    r0, r1 = np.empty(n, np.uint64), np.empty(n, np.uint64)
    r2, r3 = np.empty(n, np.uint64), np.empty(n, np.uint64)
    spare, z = np.zeros(n), np.zeros(n)
    inside, tact = np.zeros((3, n)), np.zeros((3, n))
    target = np.full(n, w.start, np.int64)
    x, h, m = stack_zeros_2d(n_in, n), stack_zeros_2d(H, n), stack_zeros_2d(M, n)
    y, work = stack_zeros_2d(n_out, n), stack_zeros_2d(H + M + 1, n)
    v, cw, sw = np.zeros(n), np.zeros(n), np.zeros(n)
    rew, visit, goal = np.zeros(n), np.zeros(n, np.int64), np.zeros(n, np.int64)
    want_stats = st.shape[0] > 0
    memory_stats = st.shape[1] > N_VISIT_STATS
    prev, last_dest = np.full(n, -1, np.int64), np.full(n, -1, np.int64)
    armed = np.zeros(n, np.int64)
    for a in range(n):  # start: seed, random position and heading (sec. 3.2)
        start_agent(a, seeds[a], lm, w, px, py, hc, hs, r0, r1, r2, r3, inside)
        fit[a] = 0.0
    for k in range(H):
        h[k, :] = W[off[7] + k]
    for i in range(M):
        m[i, :] = W[off[8] + i]
    for t in range(w.steps):
        ph = layout_phase(t, w)
        fx, fy = lm[ph, FOOD, 0], lm[ph, FOOD, 1]
        wx, wy = lm[ph, WATER, 0], lm[ph, WATER, 1]
        nx, ny = lm[ph, NEST, 0], lm[ph, NEST, 1]
        # -- noise: a Box-Muller pair every second step
        if t % 2 == 0:
            for a in range(n):
                draw_noise(a, r0, r1, r2, r3, z, spare)
        else:
            for a in range(n):
                z[a] = spare[a]
        # -- sensing: nearest landmark in the view cone, its colour, tactile units
        sense(0, n, px, py, hc, hs, z, tact, fx, fy, wx, wy, nx, ny, w, x)
        for a in range(n):
            goal[a] = target_landmark(target[a])
        # -- the controller
        if w.policy == 0:
            fixed_step(W, off, sizes, x, h, m, y, work)
        elif w.policy == 1:
            for a in range(n):
                y[0, a], y[1, a] = scripted_wheels(px[a], py[a], hc[a], hs[a], goal[a],
                                                   fx, fy, wx, wy, nx, ny)  # fmt: skip
        elif w.policy == 3:
            for a in range(n):
                y[0, a] = clip(acts[a, t, 0], 0.0, 1.0)
                y[1, a] = clip(acts[a, t, 1], 0.0, 1.0)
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
        # -- differential drive (eq. 4), integrated in physics substeps; visits
        if w.substeps == 5:  # the paper's 50 ms of 10 ms steps: an agent's state in registers
            for a in range(n):
                va, ca, sa = wheels(y[0, a], y[1, a], w)
                q = agent_state(a, px, py, hc, hs, inside, tact, target, 0.0, -1)
                q = substep(q, va, ca, sa, fx, fy, wx, wy, nx, ny, w)
                q = substep(q, va, ca, sa, fx, fy, wx, wy, nx, ny, w)
                q = substep(q, va, ca, sa, fx, fy, wx, wy, nx, ny, w)
                q = substep(q, va, ca, sa, fx, fy, wx, wy, nx, ny, w)
                q = substep(q, va, ca, sa, fx, fy, wx, wy, nx, ny, w)
                store_state(a, q, px, py, hc, hs, inside, tact, target, rew, visit)
                hc[a], hs[a] = unit_heading(q[2], q[3])
                fit[a] += q[11]
        else:
            for a in range(n):
                set_wheels(a, y[0, a], y[1, a], w, v, cw, sw, rew, visit)
            for _ in range(w.substeps):
                for a in range(n):
                    substep_agent(a, px, py, hc, hs, v, cw, sw, inside, tact, target, rew,
                                  visit, fx, fy, wx, wy, nx, ny, w)  # fmt: skip
            for a in range(n):
                end_step_agent(a, hc, hs)
                fit[a] += rew[a]
        if rec:
            for a in range(n):
                tr_f[a, t, tr_f.shape[2] - 1] = rew[a]
                tr_i[a, t, 1] = visit[a]
        if want_stats:
            changed = t > 0 and layout_phase(t - 1, w) != ph
            # one loop per count, each agent's in the same order (swap, visit, memory): a
            # visit is rare, so the branch-heavy visit_stats runs only for the agents with one
            if changed:
                for a in range(n):
                    swap_stats(goal[a], armed, st, a)
            for a in range(n):
                if visit[a] >= 0:
                    visit_stats(visit[a], goal[a], prev, last_dest, armed, st, a)
            if memory_stats and tag_size(sizes[5]) == 1:
                for a in range(n):
                    memory_goal_stats(M, goal[a], m, st, a)
            elif memory_stats:  # a brain without memory units: its state is its hidden layer
                for a in range(n):
                    memory_goal_stats(H, goal[a], h, st, a)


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
    acts: np.ndarray,
    stats: np.ndarray | None = None,
) -> np.ndarray:
    """Fitness (R,) of R agents: packed brain rows (R, P), seeds (R,) uint64, landmark
    phases ``lm`` (3, 3, 2). With ``rec``, fills ``tr_f`` (R, T, 3 + n_in + H + M + n_out +
    1) and ``tr_i`` (R, T, 2); else they may be empty. ``acts`` (R, T, 2): the wheel outputs
    of the ``replay`` policy (clipped to [0, 1]); else it may be empty. ``stats`` (R, 6)
    int64, zeroed, receives the visit counts of :func:`visit_stats` when given (6 columns);
    with ``6 + 4 * 2**M`` columns also the (memory pattern, goal) step counts of
    :func:`memory_goal_stats`.

    The compiled kernel (:func:`_rollout`) gets the brain's sizes as a type
    (:func:`~evobrains.brains._common.sizes_tag`): one compilation (cached on disk) per shape."""
    sizes = sizes_tag(dims, use_ctx, use_mem)
    st = np.zeros((0, N_VISIT_STATS), np.int64) if stats is None else stats
    block = stack_block(block, dims)
    return _rollout(packed, seeds, lm, w, off, sizes, share_block(packed.shape[0], block),
                    rec, tr_f, tr_i, acts, st, simd_lanes())  # fmt: skip


@njit(cache=True, parallel=True, error_model="numpy")
def _rollout(
    packed: np.ndarray,
    seeds: np.ndarray,
    lm: np.ndarray,
    w: WorldConsts,
    off: np.ndarray,
    sizes: tuple,
    block: int,
    rec: bool,
    tr_f: np.ndarray,
    tr_i: np.ndarray,
    acts: np.ndarray,
    st: np.ndarray,
    lanes: int,
) -> np.ndarray:
    """:func:`rollout`, compiled for the sizes in the type of ``sizes``. A block that is not
    a whole number of ``lanes`` (but for one or two rows) is padded with copies of its first
    row, whose results are dropped (an agent's numbers never depend on its neighbours)."""
    R = packed.shape[0]
    fit = np.zeros(R)
    nb = (R + block - 1) // block
    replay = w.policy == 3
    counted = st.shape[0] > 0
    for b in prange(nb):
        lo = b * block
        hi = min(lo + block, R)
        ac = acts[lo:hi] if replay else acts
        sb = st[lo:hi] if counted else st
        n = hi - lo
        full = ((n + lanes - 1) // lanes) * lanes
        # a lone scalar row costs less than a vector of copies (measured: 4 lanes, AVX2)
        if n % lanes > lanes // 4 and not rec and not replay:
            pk = np.empty((full, packed.shape[1]))
            sd = np.empty(full, np.uint64)
            for r in range(full):
                src = lo + r if r < n else lo
                pk[r] = packed[src]
                sd[r] = seeds[src]
            fb = np.zeros(full)
            sp = np.zeros((full, st.shape[1]), np.int64) if counted else st
            _run_block(pk, sd, lm, w, off, sizes, fb, rec, tr_f, tr_i, acts, sp)
            for r in range(n):
                fit[lo + r] = fb[r]
                if counted:
                    for c in range(st.shape[1]):
                        st[lo + r, c] = sp[r, c]
        elif rec:
            _run_block(packed[lo:hi], seeds[lo:hi], lm, w, off, sizes, fit[lo:hi], rec,
                       tr_f[lo:hi], tr_i[lo:hi], ac, sb)  # fmt: skip
        else:
            _run_block(packed[lo:hi], seeds[lo:hi], lm, w, off, sizes, fit[lo:hi], rec,
                       tr_f, tr_i, ac, sb)  # fmt: skip
    return fit

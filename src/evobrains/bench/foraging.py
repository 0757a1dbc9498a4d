"""Throughput of the foraging kernel, against a plain ``prange`` kernel of the same work.

``run(json=False, quick=False) -> dict`` is what ``evobrains bench`` calls. For each brain:
``agent_steps_per_s`` (all threads, at most 2 here), ``agent_steps_per_s_1thread``,
``compile_s`` (first call in this process: cache load or compile), and
``baseline_agent_steps_per_s``: the same episodes by :func:`plain_rollout`, the plain
``prange`` kernel a user would write first (one agent per iteration, scalar loops, libm math),
measured in the same run; ``speedup`` is the ratio. Timings are the best of ``repeats`` runs
(5; quick: 2), kernel and baseline taken in turn (the machine is shared; ratios from the
same run are what count).
"""

from __future__ import annotations

import json as _json
import math
import time
from typing import Any

import numba
import numpy as np
from numba import njit, prange

from ..brains import PACKED_BRAINS, BrainParams
from ..kernels import rng
from ..worlds.foraging import ForagingParams, ForagingProblem
from ..worlds.foraging.brain_rollout import WorldConsts

__all__ = ["run", "plain_rollout"]


@njit(cache=True, parallel=True)
def plain_rollout(
    packed: np.ndarray,
    seeds: np.ndarray,
    lm: np.ndarray,
    w: WorldConsts,
    off: np.ndarray,
    dims: tuple,
    use_ctx: bool,
    use_mem: bool,
) -> np.ndarray:
    """Fitness (R,) of the episodes ``rollout`` runs, the way a competent user writes them
    first: ``prange`` over agents, each agent a scalar loop over time; its weights as 2-D
    views of its packed row, its state in small arrays (swapped, not copied), libm math, the
    same start, Box-Muller noise from the same xoshiro stream, the same five physics substeps
    per control step with visits scored at every substep. Nothing in it is slow on purpose;
    it is not the bit-for-bit twin (that is ``worlds.foraging.reference``): libm's last ulp differs
    from the kernel's branch-free math, so a few episodes in a thousand end differently."""
    n_in, n_out, H, M = dims
    R = packed.shape[0]
    fit = np.zeros(R)
    for a in prange(R):
        p = packed[a]
        w_xh = p[off[0] : off[0] + n_in * H].reshape(n_in, H)
        w_hh = p[off[1] : off[1] + H * H].reshape(H, H)
        w_mh = p[off[2] : off[2] + M * H].reshape(M, H)
        w_ho = p[off[3] : off[3] + H * n_out].reshape(H, n_out)
        w_xm = p[off[4] : off[4] + n_in * M].reshape(n_in, M)
        w_mm = p[off[5] : off[5] + M * M].reshape(M, M)
        thr = p[off[6] : off[6] + M]
        h = p[off[7] : off[7] + H].copy()
        m = p[off[8] : off[8] + M].copy()
        hn, mn, x = np.empty(H), np.empty(M), np.zeros(n_in)
        s0, s1, s2, s3 = rng.seed_state(seeds[a])
        u0, s0, s1, s2, s3 = rng.uniform(s0, s1, s2, s3)
        u1, s0, s1, s2, s3 = rng.uniform(s0, s1, s2, s3)
        u2, s0, s1, s2, s3 = rng.uniform(s0, s1, s2, s3)
        px, py = u0 * w.arena, u1 * w.arena
        th = 2 * math.pi * u2
        c, s = math.cos(th), math.sin(th)
        in0 = (px - lm[0, 0, 0]) ** 2 + (py - lm[0, 0, 1]) ** 2 < w.reach2
        in1 = (px - lm[0, 1, 0]) ** 2 + (py - lm[0, 1, 1]) ** 2 < w.reach2
        in2 = (px - lm[0, 2, 0]) ** 2 + (py - lm[0, 2, 1]) ** 2 < w.reach2
        inside = np.array([in0, in1, in2])
        tact = np.zeros(3)
        idx, f, z1 = w.start, 0.0, 0.0
        for t in range(w.steps):
            ph = 0 if t < w.t_change1 else (1 if t < w.t_change2 else 2)
            if t % 2 == 0:
                v1, s0, s1, s2, s3 = rng.uniform(s0, s1, s2, s3)
                v2, s0, s1, s2, s3 = rng.uniform(s0, s1, s2, s3)
                r = math.sqrt(-2.0 * math.log(1.0 - v1))
                z, z1 = r * math.cos(2 * math.pi * v2), r * math.sin(2 * math.pi * v2)
            else:
                z = z1
            best, bj, rel = np.inf, -1, 0.0
            for j in range(3):
                dx, dy = lm[ph, j, 0] - px, lm[ph, j, 1] - py
                fwd, d2 = c * dx + s * dy, dx * dx + dy * dy
                if fwd > 0 and fwd * fwd >= w.cos2_half * d2 and d2 < best:
                    best, bj, rel = d2, j, math.atan2(c * dy - s * dx, fwd)
            x[0] = min(max(0.5 + rel * w.inv_view + w.noise_sd * z, 0.0), 1.0) if bj >= 0 else 0.0
            x[1] = 1.0 if bj == 0 else 0.0
            x[2] = 1.0 if bj == 2 else 0.0
            x[3] = 1.0 if bj == 1 else 0.0
            x[4], x[5] = tact[0], tact[1]
            if w.n_tactile == 3:
                x[6] = tact[2]
            if use_mem:
                for i in range(M):
                    acc = 0.0
                    for j in range(n_in):
                        acc += w_xm[j, i] * x[j]
                    for k in range(M):
                        acc += w_mm[k, i] * m[k]
                    mn[i] = 1.0 if 1.0 / (1.0 + math.exp(-acc)) >= thr[i] else 0.0
                m, mn = mn, m
            for k in range(H):
                acc = 0.0
                for j in range(n_in):
                    acc += w_xh[j, k] * x[j]
                if use_ctx:
                    for q in range(H):
                        acc += w_hh[q, k] * h[q]
                if use_mem:
                    for i in range(M):
                        acc += w_mh[i, k] * m[i]
                hn[k] = 1.0 / (1.0 + math.exp(-acc))
            h, hn = hn, h
            y0, y1 = 0.0, 0.0
            for k in range(H):
                y0 += w_ho[k, 0] * h[k]
                y1 += w_ho[k, 1] * h[k]
            y0, y1 = 1.0 / (1.0 + math.exp(-y0)), 1.0 / (1.0 + math.exp(-y1))
            v = 0.5 * w.max_speed * (y0 + y1) * w.dt
            om = w.max_speed * (y1 - y0) / w.track * w.dt
            cw, sw = math.cos(om), math.sin(om)
            for _ in range(w.substeps):
                px = min(max(px + v * c, 0.0), w.arena)
                py = min(max(py + v * s, 0.0), w.arena)
                c, s = c * cw - s * sw, s * cw + c * sw
                for j in range(3):
                    dx, dy = px - lm[ph, j, 0], py - lm[ph, j, 1]
                    now = dx * dx + dy * dy < w.reach2
                    if now and not inside[j]:
                        tl = 0 if idx == 0 else (1 if idx == 2 else 2)
                        gain = w.nest_reward if j == 2 else 1.0
                        if tl == j:
                            f += gain
                            tact[j] = 1.0
                            idx = (idx + 1) & 3
                        else:
                            f -= gain
                    if not now:
                        tact[j] = 0.0
                    inside[j] = now
            nrm = math.sqrt(c * c + s * s)
            c, s = c / nrm, s / nrm
        fit[a] = f
    return fit


def _best_times(calls: list[tuple[Any, tuple]], repeats: int) -> list[float]:
    """The best of ``repeats`` timings of each call, the calls taken in turn: a slow spell
    of the shared machine falls on all of them, not on one side of a ratio."""
    best = [math.inf] * len(calls)
    for _ in range(repeats):
        for i, (fn, args) in enumerate(calls):
            t = time.perf_counter()
            fn(*args)
            best[i] = min(best[i], time.perf_counter() - t)
    return best


def run(json: bool = False, quick: bool = False) -> dict[str, Any]:
    """Benchmark every brain on the paper's world (changing environment, T = 2000)."""
    n_agents, lifetime, repeats = (200, 20.0, 2) if quick else (1000, 100.0, 5)
    threads = min(2, numba.config.NUMBA_NUM_THREADS)
    prev = numba.get_num_threads()
    world = ForagingParams(environment="changing", lifetime=lifetime)
    out: dict[str, Any] = {
        "agents": n_agents,
        "steps": world.steps,
        "threads": threads,
        "brains": {},
    }
    try:
        for name in PACKED_BRAINS:
            pr = ForagingProblem(world, BrainParams(name=name), 0)
            g = pr.layout.random(np.random.default_rng(0), n_agents)
            seeds = np.arange(n_agents, dtype=np.uint64)[:, None]
            packed = np.ascontiguousarray(pr.brain.pack(g, pr.layout, pr.packing))
            pk = pr.packing
            args = (packed, seeds[:, 0], pr.landmarks, pr.consts, pk.offsets,
                    (pk.n_in, pk.n_out, pk.H, pk.M), pr.brain.USES_CONTEXT,
                    pr.brain.USES_MEMORY)  # fmt: skip
            numba.set_num_threads(threads)
            t0 = time.perf_counter()
            pr.evaluate(g[:1], seeds[:1])
            compile_s = time.perf_counter() - t0
            t0 = time.perf_counter()
            plain_rollout(*(a[:1] if i < 2 else a for i, a in enumerate(args)))
            compile_base = time.perf_counter() - t0
            work = n_agents * world.steps
            pair = [(pr.evaluate, (g, seeds)), (plain_rollout, args)]
            fast, base = _best_times(pair, repeats)
            numba.set_num_threads(1)
            fast1, base1 = _best_times(pair, repeats)
            agree = float(np.mean(pr.evaluate(g, seeds)[:, 0] == plain_rollout(*args)))
            out["brains"][name] = {
                "agent_steps_per_s": work / fast,
                "agent_steps_per_s_1thread": work / fast1,
                "compile_s": compile_s,
                "baseline_agent_steps_per_s": work / base,
                "baseline_agent_steps_per_s_1thread": work / base1,
                "baseline_compile_s": compile_base,
                "speedup": base / fast,
                "speedup_1thread": base1 / fast1,
                "fitness_agreement_with_baseline": agree,
            }
    finally:
        numba.set_num_threads(prev)
    if json:
        print(_json.dumps(out, indent=2))
    else:
        print(f"foraging: {n_agents} agents x {world.steps} steps, {threads} threads")
        for name, r in out["brains"].items():
            print(
                f"  {name:6s} {r['agent_steps_per_s'] / 1e6:6.1f} M agent-steps/s "
                f"(1 thread {r['agent_steps_per_s_1thread'] / 1e6:5.1f} M), baseline prange "
                f"{r['baseline_agent_steps_per_s'] / 1e6:5.1f} M -> x{r['speedup']:.2f}; "
                f"first call {r['compile_s']:.2f} s"
            )
    return out

"""A readable one-agent foraging episode, for tests only: the compiled kernel must match it.

It follows :mod:`.brain_rollout` step by step in plain Python, but reads the brain from
its *decoded* matrices (only the used units, no padding), so it checks the packing too.
Math and random draws are the same functions the kernel inlines (:mod:`._fastmath`,
:mod:`._rng`), called one value at a time.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...kernels import fastmath as fm
from ...kernels import rng
from .physics import FOOD, NEST, WATER, WorldConsts, clip, steer_to, target_landmark


def _sig_sum(terms: list[tuple[np.ndarray, list[float]]], unit: int) -> float:
    """sum over sources, in order, of w[j, unit] * value[j]."""
    acc = 0.0
    for wmat, values in terms:
        for j, val in enumerate(values):
            acc += float(wmat[j, unit]) * val
    return acc


def _uniform(state: list) -> tuple[float, list]:
    """One draw; numba returns uint64 state as Python ints, so re-type them."""
    u, *state = rng.uniform(*(np.uint64(v) for v in state))
    return u, state


def brain_step(net: dict[str, Any], x: list[float], h: list[float],
               m: list[float]) -> tuple[list[float], list[float], list[float]]:  # fmt: skip
    """One step of the decoded network (eq. 1-3): (outputs, hidden, memory)."""
    nh, nm = net["n_hidden"], net["n_memory"]
    memory, context = "w_im" in net, "w_ch" in net  # the parts the decoded brain has
    if memory:  # memory first; binary by threshold (eq. 3)
        m = [
            1.0
            if fm.sigmoid(_sig_sum([(net["w_im"], x), (net["w_mm"], m)], i)) >= net["thresh"][i]
            else 0.0
            for i in range(nm)
        ]
    terms = [(net["w_ih"], x)]
    if context:
        terms.append((net["w_ch"], h))
    if memory:
        terms.append((net["w_mh"], m))
    h = [fm.sigmoid(_sig_sum(terms, k)) for k in range(nh)]
    y = [fm.sigmoid(_sig_sum([(net["w_ho"], h)], o)) for o in range(net["w_ho"].shape[1])]
    return y, h, m


def episode(net: dict[str, Any] | None, seed: int, lm: np.ndarray, w: WorldConsts) -> dict:
    """Run one episode; ``net`` is a brain's decode() (None for the scripted/idle policy).

    Returns fitness and per-step lists: pose, inputs, hidden, memory, outputs, reward,
    visit (landmark entered, -1 none) and goal (the landmark the sequence expects).
    """
    s = list(rng.seed_state(np.uint64(seed)))
    u0, s = _uniform(s)
    u1, s = _uniform(s)
    u2, s = _uniform(s)
    px, py = u0 * w.arena, u1 * w.arena
    hs, hc = fm.sincos(2.0 * np.pi * u2)
    inside = [
        (px - lm[0, j, 0]) * (px - lm[0, j, 0]) + (py - lm[0, j, 1]) * (py - lm[0, j, 1]) < w.reach2
        for j in range(3)
    ]
    tact = [0.0, 0.0, 0.0]
    target, fitness, spare = w.start, 0.0, 0.0
    h = list(net["h0"]) if net is not None and "w_ch" in net else [0.0] * 16
    m = list(net["m0"]) if net is not None and "w_im" in net else []
    out = {k: [] for k in ("pose", "inputs", "hidden", "memory", "outputs", "reward")}
    out.update(visit=[], goal=[])
    for t in range(w.steps):
        if w.swaps > 0:  # training episodes with more swaps: phases 0 and 1 in turn
            ph = (t * (w.swaps + 1) // w.steps) % 2
        else:
            ph = (t >= w.t_change1) + (t >= w.t_change2)
        if t % 2 == 0:
            u1, s = _uniform(s)
            u2, s = _uniform(s)
            z, spare = rng.normal_pair(u1, u2)
        else:
            z = spare
        # sensing: the nearest landmark inside the view cone
        best, bj, blat, bfwd = math.inf, -1, 0.0, 1.0
        for j in range(3):
            dx, dy = lm[ph, j, 0] - px, lm[ph, j, 1] - py
            fwd, lat = hc * dx + hs * dy, hc * dy - hs * dx
            d2 = dx * dx + dy * dy
            if fwd > 0.0 and fwd * fwd >= w.cos2_half * d2 and d2 < best:
                best, bj, blat, bfwd = d2, j, lat, fwd
        angle = clip(0.5 + fm.atan2(blat, bfwd) * w.inv_view + w.noise_sd * z, 0.0, 1.0)
        x = [angle if bj >= 0 else 0.0, float(bj == FOOD), float(bj == NEST), float(bj == WATER)]
        x += [tact[FOOD], tact[WATER]] + ([tact[NEST]] if w.n_tactile == 3 else [])
        goal = target_landmark(target)
        if w.policy == 0:
            y, h, m = brain_step(net, x, h, m)
        elif w.policy == 1:
            y = list(steer_to(px, py, hc, hs, lm[ph, goal, 0], lm[ph, goal, 1]))
        else:
            y = [0.0, 0.0]
        out["pose"].append((px, py, fm.atan2(hs, hc)))
        out["inputs"].append(x)
        out["hidden"].append(list(h) if net is not None else [])
        out["memory"].append(list(m))
        out["outputs"].append(y)
        out["goal"].append(goal)
        # differential drive, physics substeps, visits
        vl, vr = w.max_speed * y[0], w.max_speed * y[1]
        v = 0.5 * (vl + vr) * w.dt
        sw, cw = fm.sincos((vr - vl) / w.track * w.dt)
        reward, visit = 0.0, -1
        for _ in range(w.substeps):
            px = clip(px + v * hc, 0.0, w.arena)
            py = clip(py + v * hs, 0.0, w.arena)
            hc, hs = hc * cw - hs * sw, hs * cw + hc * sw
            for j in range(3):
                dx, dy = px - lm[ph, j, 0], py - lm[ph, j, 1]
                now = dx * dx + dy * dy < w.reach2
                if now and not inside[j]:
                    visit = j
                    gain = w.nest_reward if j == NEST else 1.0
                    if target_landmark(target) == j:  # in order: +1, tactile on, advance
                        reward += gain
                        tact[j] = 1.0
                        target = (target + 1) & 3
                    else:
                        reward -= gain
                if not now:
                    tact[j] = 0.0
                inside[j] = now
        nrm = math.sqrt(hc * hc + hs * hs)
        hc, hs = hc / nrm, hs / nrm
        fitness += reward
        out["reward"].append(reward)
        out["visit"].append(visit)
    out = {k: np.array(v, dtype=np.int64 if k in ("visit", "goal") else np.float64)
           for k, v in out.items()}  # fmt: skip
    out["fitness"] = fitness
    return out

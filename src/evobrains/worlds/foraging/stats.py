"""Statistics of foraging episodes: from a traced episode (the readable side) and from the
compiled rollout's counts (behaviour descriptors for quality-diversity searches)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .brain_rollout import N_VISIT_STATS, NEST

__all__ = [
    "DESCRIPTOR_VISITS",
    "nest_alternation",
    "descriptor",
    "memory_information",
    "layout_phases",
    "swap_first_visit",
    "episode_stats",
]

DESCRIPTOR_VISITS = 32.0  # in-order visits per episode that fill the descriptor's axis


def nest_alternation(visited: np.ndarray) -> float:
    """Share of successive departures from the nest whose destinations differ (F then W, or
    W then F). The sequence needs 1.0: which way to leave the nest depends on where the
    agent came from, the task's non-Markovian step. A loop through the three landmarks
    always leaves the nest the same way: 0.0. NaN with fewer than two departures."""
    v = np.asarray(visited)
    v = v[np.r_[True, v[1:] != v[:-1]]] if v.size else v  # re-entering the same: one stay
    dest = v[1:][v[:-1] == NEST]
    if dest.size < 2:
        return float("nan")
    return float(np.mean(dest[1:] != dest[:-1]))


def descriptor(name: str, c: np.ndarray, episodes: int) -> np.ndarray:
    """Descriptor ``name`` (``foraging.DESCRIPTORS``) of each row of pooled counts ``c``
    (N, C)."""
    if name in _SHARES:  # column ``part`` of column ``whole``; 0 where ``whole`` is 0
        whole, part = _SHARES[name]
        return np.where(c[:, whole] > 0, c[:, part] / np.maximum(c[:, whole], 1), 0.0)
    if name == "in_order_visits":
        return np.minimum(c[:, 0] / episodes / DESCRIPTOR_VISITS, 1.0)
    return memory_information(c)


# the descriptors that are a share of one visit count in another (brain_rollout.visit_stats)
_SHARES = {"nest_alternation": (2, 3), "swap_first_visit": (4, 5)}


def memory_information(counts: np.ndarray) -> np.ndarray:
    """What the memory units hold about the sequence: the mutual information between the memory
    pattern and the goal, over the control steps counted in ``counts`` (..., ``N_VISIT_STATS`` +
    4 * 2**M) (:meth:`ForagingProblem.evaluate_visits` with ``memory=True``, summed over the
    episodes to pool), as a share of the goal's entropy: 1 when the pattern tells the goal (the
    certificate's two flip-flops), 0 when it tells nothing (constant memory, or memory that
    follows something else). Its plug-in estimate from the counts: a stepping stone's measure
    for searches (a controller that stores the phase before it uses it)."""
    c = np.asarray(counts, dtype=np.float64)[..., N_VISIT_STATS:]
    joint = c.reshape(*c.shape[:-1], -1, 4)  # (..., patterns, goal)
    n = joint.sum(axis=(-2, -1), keepdims=True)
    p = joint / np.maximum(n, 1.0)
    pm, pg = p.sum(axis=-1, keepdims=True), p.sum(axis=-2, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        mi = np.where(p > 0, p * np.log(p / (pm * pg)), 0.0).sum(axis=(-2, -1))
        hg = -np.where(pg > 0, pg * np.log(pg), 0.0).sum(axis=(-2, -1))
    return np.where(hg > 1e-12, np.clip(mi / np.maximum(hg, 1e-12), 0.0, 1.0), 0.0)


def layout_phases(landmarks: np.ndarray) -> np.ndarray:
    """(T,) the layout's phase at each step of a trace, read from its landmark positions
    (T, 3, 2): 0 at the start, one more at each step where they move."""
    lm = np.asarray(landmarks)
    return np.cumsum(np.r_[False, np.any(lm[1:] != lm[:-1], axis=(1, 2))])


def swap_first_visit(visit: np.ndarray, goal: np.ndarray, phase: np.ndarray) -> tuple[int, int]:
    """(changes, right) of one episode: the changes of layout (``phase`` (T,) moves: food
    and water swap) that come while the goal is food or water, and those whose first
    visit afterwards is that goal. A controller that picks its way by the colour gets them
    right; one that has learnt where food and water lie enters the other one. The
    readable twin of the rollout's count (``brain_rollout.swap_stats``), by the changes
    rather than step by step: the report calls it on every test episode."""
    visits = np.flatnonzero(np.asarray(visit) >= 0)
    at = np.flatnonzero(np.diff(np.asarray(phase))) + 1  # the steps where the layout changed
    ends = np.r_[at[1:], len(phase)]  # a visit at the next change belongs to that one
    changes = right = 0
    for t, end in zip(at, ends):
        if goal[t] == NEST:
            continue
        changes += 1
        i = np.searchsorted(visits, t)  # the first visit at or after the change
        if i < visits.size and visits[i] < end and visit[visits[i]] == goal[visits[i]]:
            right += 1
    return changes, right


def episode_stats(trace: dict[str, Any]) -> dict[str, float]:
    """Visits of one episode (:meth:`ForagingProblem.trace`): in order, out of order,
    completed F-N-W-N cycles, and how often the destination after the nest alternates
    (:func:`nest_alternation`). ``in_order_fraction`` is this episode's in-order visits /
    all its visits, 0 for an episode without visits; averaged over episodes it weighs every
    episode alike (the pooled fraction, all episodes' visits together, is reported beside
    it). With the trace's ``landmarks``, also ``swap_changes`` and ``swap_right``
    (:func:`swap_first_visit`)."""
    visit, goal = trace["visit"], trace["goal"]
    at = np.flatnonzero(visit >= 0)
    correct = visit[at] == goal[at]
    n_ok, n_bad = int(correct.sum()), int((~correct).sum())
    out = {
        "fitness": float(trace["fitness"]),
        "correct_visits": n_ok,
        "wrong_visits": n_bad,
        "in_order_fraction": n_ok / max(n_ok + n_bad, 1),
        "cycles": n_ok // 4,
        "nest_alternation": nest_alternation(visit[at]),
    }
    if "landmarks" in trace:
        phase = layout_phases(trace["landmarks"])
        out["swap_changes"], out["swap_right"] = swap_first_visit(visit, goal, phase)
    return out

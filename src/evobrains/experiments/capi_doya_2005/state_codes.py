"""What a brain's state tells of the sequence: its on/off units' patterns as a lookup table
of the next target (the paper's Fig. 8 reading of the LRNN's memory, and the same reading of
any brain's hidden units), and the position in the F-N-W-N cycle a trace is at."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...worlds.foraging import FOOD, WATER

__all__ = ["memory_code_accuracy", "seq_pos", "state_goal_accuracy"]


def memory_code_accuracy(traces: list[dict[str, Any]], *, key: str = "goal") -> dict[str, float]:
    """How well the binary memory state predicts the next target.

    A lookup table memory pattern -> most frequent ``key`` is fitted on the first half of the
    episodes and scored on the second half (cross-fitted both ways); the baseline always
    predicts the most frequent target. ``key="phase"`` scores the position in the F-N-W-N
    cycle (4 classes: the nest after food differs from the nest after water). A tie goes to
    the label seen first (``collections.Counter.most_common``'s order; the readable twin
    is in tests/test_capi_doya.py).
    """

    def codes(trs: list[dict[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
        """(pattern as an integer, label) of every step, in order."""
        if not trs:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)

        def rows(tr: dict[str, Any]) -> np.ndarray:  # (T, units); a brain without memory: 0
            m = np.asarray(tr["memory"], dtype=np.float64)
            return m.reshape(len(tr["goal"]), -1 if m.size else 0)

        m = np.concatenate([rows(tr) for tr in trs])
        bits = (m >= 0.5).astype(np.int64) << np.arange(m.shape[1], dtype=np.int64)
        y = np.concatenate([tr["goal"] if key == "goal" else tr["seq_pos"] for tr in trs])
        return bits.sum(axis=1), np.asarray(y, dtype=np.int64)

    def most_common(keys: np.ndarray, y: np.ndarray, n_keys: int, n_y: int) -> np.ndarray:
        """(n_keys,) the most frequent label per key, ties to the first seen (-1: unseen)."""
        flat = keys * n_y + y
        count = np.bincount(flat, minlength=n_keys * n_y).reshape(n_keys, n_y)
        first = np.full(n_keys * n_y, y.size, np.int64)
        np.minimum.at(first, flat, np.arange(y.size))
        first = first.reshape(n_keys, n_y)
        best = np.where(count == count.max(axis=1, keepdims=True), first, y.size + 1)
        return np.where(count.max(axis=1) > 0, np.argmin(best, axis=1), -1)

    half = max(1, len(traces) // 2)
    folds = [(traces[:half], traces[half:]), (traces[half:], traces[:half])]
    acc, base = [], []
    for fit_on, test_on in folds:
        if not fit_on or not test_on:
            continue
        pf, yf = codes(fit_on)
        pt, yt = codes(test_on)
        n_keys = int(max(pf.max(), pt.max())) + 1
        n_y = int(max(yf.max(), yt.max())) + 1
        prior = int(most_common(np.zeros_like(yf), yf, 1, n_y)[0])
        table = most_common(pf, yf, n_keys, n_y)
        guess = np.where(table[pt] >= 0, table[pt], prior)
        acc.append(float(np.mean(guess == yt)))
        base.append(float(np.mean(yt == prior)))
    return {"accuracy": float(np.mean(acc)), "baseline": float(np.mean(base))}


def seq_pos(trace: dict[str, Any]) -> np.ndarray:
    """Position 0..3 in F, N, W, N from the goal track (N after F = 1, N after W = 3)."""
    goal = np.asarray(trace["goal"])
    fw = (goal == FOOD) | (goal == WATER)
    # the last food or water goal at or before each step (food before the first one)
    last = np.maximum.accumulate(np.where(fw, np.arange(goal.size), -1))
    last_fw = np.where(last >= 0, goal[np.maximum(last, 0)], FOOD)
    nest_pos = np.where(last_fw == FOOD, 1, 3)
    return np.where(goal == FOOD, 0, np.where(goal == WATER, 2, nest_pos)).astype(np.int64)


def state_goal_accuracy(traces: list[dict[str, Any]]) -> dict[str, float | None]:
    """What a brain's state holds of the sequence, for every brain alike: how well its hidden
    units, read as on/off at 0.5, predict the next target (:func:`memory_code_accuracy`'s
    lookup table, cross-fitted), its binary memory units' the same (None: a brain without
    them), and the baseline (always the commonest target). An Elman network can keep the
    phase in its context as the LRNN keeps it in its memory units; this measures both."""
    hidden = memory_code_accuracy([{**tr, "memory": tr["hidden"]} for tr in traces])
    has_memory = any(np.size(tr["memory"]) for tr in traces)
    memory = memory_code_accuracy(traces)["accuracy"] if has_memory else None
    return {
        "hidden_goal_accuracy": hidden["accuracy"],
        "memory_goal_accuracy": memory,
        "goal_baseline": hidden["baseline"],
    }

"""What the claims read the same way under every search: the paper's three brains and a
curve's rise time (:mod:`.claims` for a GA's population, :mod:`.qd_readings` for an
archive of elites)."""

from __future__ import annotations

import numpy as np

__all__ = ["BRAINS", "ENVS", "alternation", "t_rise"]

BRAINS = ("ffnn", "grnn", "lrnn")  # the paper's three brains, in its order
ENVS = ("fixed", "changing", "2tactile")  # the paper's three worlds (2tactile: sec. 4.2, end)


def t_rise(curve: np.ndarray, generations: np.ndarray, share: float = 0.9) -> int:
    """First generation at which ``curve`` has covered ``share`` of its rise to its end."""
    lo, hi = curve[0], curve[-1]
    if hi <= lo:
        return int(generations[0])
    hit = np.flatnonzero(curve >= lo + share * (hi - lo))
    return int(generations[hit[0]])


def alternation(counts: np.ndarray) -> float:
    """The nest alternation over all departures of the visit counts ``counts`` (rows of
    ``evaluate_visits``' columns: departures after the first in column 2, those that
    alternate in column 3), pooled; NaN without a departure."""
    c = counts.reshape(-1, counts.shape[-1]).sum(axis=0)
    return float(c[3] / c[2]) if c[2] else float("nan")

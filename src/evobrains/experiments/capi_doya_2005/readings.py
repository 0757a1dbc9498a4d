"""What the claims read the same way under every search: the paper's three brains and a
curve's rise time (:mod:`.claims` for a GA's population, :mod:`.archive_claims` for an
archive of elites)."""

from __future__ import annotations

import numpy as np

__all__ = ["BRAINS", "ENVS", "t_rise"]

BRAINS = ("ffnn", "grnn", "lrnn")  # the paper's three brains, in its order
ENVS = ("fixed", "changing", "2tactile")  # the paper's three worlds (2tactile: sec. 4.2, end)


def t_rise(curve: np.ndarray, generations: np.ndarray, share: float = 0.9) -> int:
    """First generation at which ``curve`` has covered ``share`` of its rise to its end."""
    lo, hi = curve[0], curve[-1]
    if hi <= lo:
        return int(generations[0])
    hit = np.flatnonzero(curve >= lo + share * (hi - lo))
    return int(generations[hit[0]])

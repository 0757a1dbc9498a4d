"""Measures of an example sequence: coverage, locality, jumps, examples needed for an error.

Pure functions of arrays (the grid cells of the training examples in order of arrival, or a
learning curve), so that claims checks and figures compute them the same way.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "first_arrival_map",
    "xy_coverage",
    "nearest_previous",
    "jump_summary",
    "examples_to_reach",
    "distinct_levels",
]


def first_arrival_map(cells: np.ndarray, grid_n: int) -> np.ndarray:
    """(grid_n, grid_n) order (0-based) of the first example in each xy column; -1 if none.

    ``cells`` is ``(N, 3)`` grid cells in order of arrival. Row = ix, column = iy.
    """
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 3)
    out = np.full((grid_n, grid_n), -1, dtype=np.int64)
    for order in range(cells.shape[0] - 1, -1, -1):  # backwards: earliest arrival wins
        out[cells[order, 0], cells[order, 1]] = order
    return out


def xy_coverage(cells: np.ndarray, grid_n: int, n: int | None = None) -> float:
    """Fraction of the xy plane's columns holding one of the first ``n`` examples."""
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 3)[:n]
    return len({(int(a), int(b)) for a, b in cells[:, :2]}) / float(grid_n * grid_n)


def nearest_previous(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each example after the first: distance to the nearest earlier example.

    Returns ``(euclidean (N,), chebyshev (N,))`` in grid cells; entry 0 is 0.
    """
    c = np.asarray(cells, dtype=np.int64).reshape(-1, 3)
    n = c.shape[0]
    eu = np.zeros(n)
    ch = np.zeros(n, dtype=np.int64)
    if n < 2:
        return eu, ch
    diff = np.abs(c[:, None, :] - c[None, :, :])  # (N, N, 3)
    later = np.tril(np.ones((n, n), dtype=bool), k=-1)  # [i, j]: j arrived before i
    d_eu = np.where(later, np.sqrt((diff**2).sum(axis=2)), np.inf)
    d_ch = np.where(later, diff.max(axis=2), np.iinfo(np.int64).max)
    eu[1:] = d_eu[1:].min(axis=1)
    ch[1:] = d_ch[1:].min(axis=1)
    return eu, ch


def jump_summary(cells: np.ndarray, *, first: int = 10, jump_cells: int = 2) -> dict[str, float]:
    """Locality of a search: how near its start it begins, and how often it jumps.

    ``start_distance_first``: mean Euclidean distance (cells) from the first example of the
    next ``first`` examples. A *jump* is an example at least ``jump_cells`` cells (Chebyshev)
    from every earlier example: farther than a one-cell mutation of any of them reaches.
    """
    c = np.asarray(cells, dtype=np.int64).reshape(-1, 3)
    _, ch = nearest_previous(c)
    jumps = ch[1:] >= jump_cells
    k = min(first, c.shape[0] - 1)
    start_d = np.linalg.norm(c[1 : 1 + k] - c[0], axis=1)
    idx = np.flatnonzero(jumps) + 1
    return {
        "start_distance_first": float(start_d.mean()) if k > 0 else 0.0,
        "jumps": int(jumps.sum()),
        "jump_fraction": float(jumps.mean()) if jumps.size else 0.0,
        "jumps_after_first": int((idx > first).sum()),
        "first_jump_at": int(idx[0]) if idx.size else -1,
    }


def examples_to_reach(n: np.ndarray, curve: np.ndarray, threshold: float, *, never: float) -> float:
    """The first ``n`` at which ``curve`` is at or below ``threshold``; ``never`` if none."""
    n = np.asarray(n, dtype=np.float64)
    hit = np.flatnonzero(np.asarray(curve) <= threshold)
    return float(n[hit[0]]) if hit.size else float(never)


def distinct_levels(levels: np.ndarray) -> float:
    """Mean over joints of the number of distinct quantised angle levels ``(N, J)`` uses."""
    levels = np.asarray(levels).reshape(levels.shape[0], -1)
    return float(np.mean([np.unique(levels[:, j]).size for j in range(levels.shape[1])]))

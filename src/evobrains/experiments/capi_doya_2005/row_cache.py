"""The keys of the report's caches: per-layout measurements that are deterministic and cost
minutes (``tuned.json``: :mod:`.tuned`; ``ceilings.json``: :func:`.levels.cached_ceilings`),
kept beside a reproduction so that a report built again spends them once (and carried by
``evobrains archive``, :data:`~evobrains.experiments.archive.CACHES`).

Each row carries its key: the settings it was measured with and a digest of the genome it
started from. A build reuses a row only when that key equals the one it would measure with,
so a changed setting or construction measures again; deleting the file does the same for all.
A file may hold rows of one arm and seed measured with different keys (``evobrains archive``
keeps both when two places measured differently, since which one a later build wants is
not known there); :func:`reused` finds the one a build can use.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np

__all__ = ["digest", "reusable", "reused"]


def digest(genome: np.ndarray) -> str:
    """A short hash of a genome's float64 bytes: the start a cached row was measured from."""
    g = np.ascontiguousarray(genome, dtype=np.float64)
    return hashlib.sha256(g.tobytes()).hexdigest()[:16]


def reusable(row: dict[str, Any] | None, key: dict[str, Any]) -> bool:
    """Whether a cached ``row`` was measured with ``key`` (every field equal)."""
    return row is not None and all(row.get(k) == v for k, v in key.items())


def reused(rows: list[dict[str, Any]] | None, arm: str, seed: int,
           key: dict[str, Any]) -> dict[str, Any] | None:  # fmt: skip
    """The first of ``rows`` for ``arm`` and ``seed`` measured with ``key``; None: none is."""
    for r in rows or []:
        if r.get("arm") == arm and int(r.get("seed", -1)) == int(seed) and reusable(r, key):
            return r
    return None

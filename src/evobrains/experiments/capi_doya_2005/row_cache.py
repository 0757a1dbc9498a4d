"""The keys of the report's caches: per-layout measurements that are deterministic and cost
minutes (``tuned.json``: :mod:`.tuned`; ``ceilings.json``: :func:`.levels.cached_ceilings`),
kept beside a reproduction so that a report built again spends them once (and carried by
``evobrains archive``, :data:`~evobrains.experiments.archive.CACHES`).

Each row carries its key: the settings it was measured with and a digest of the genome it
started from. A build reuses a row only when that key equals the one it would measure with,
so a changed setting or construction measures again; deleting the file does the same for all.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np

__all__ = ["digest", "reusable"]


def digest(genome: np.ndarray) -> str:
    """A short hash of a genome's float64 bytes: the start a cached row was measured from."""
    g = np.ascontiguousarray(genome, dtype=np.float64)
    return hashlib.sha256(g.tobytes()).hexdigest()[:16]


def reusable(row: dict[str, Any] | None, key: dict[str, Any]) -> bool:
    """Whether a cached ``row`` was measured with ``key`` (every field equal)."""
    return row is not None and all(row.get(k) == v for k, v in key.items())

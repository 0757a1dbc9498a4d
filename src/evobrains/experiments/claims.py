"""Claims, measured: each paper claim becomes a check that computes its numbers and can fail.

``claims.json`` is a list of objects with keys ``id``, ``claim``, ``measured``, ``passed``
(and ``note``); a claim judged by a claims registry (:mod:`.verdicts`) also has ``rule``,
``source`` and ``registry_sha256``. The statistics (one-sided Mann-Whitney U for "A > B"
across seeds, a bootstrap interval of a mean or a difference of means) are
:mod:`.statistics`', re-exported here. ``ALPHA`` is every study's one-sided significance level.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..runs.atomic import atomic_write_json
from .statistics import bootstrap_ci, mann_whitney_greater

__all__ = [
    "ALPHA",
    "Claim",
    "write_claims",
    "read_claims",
    "mann_whitney_greater",
    "bootstrap_ci",
    "nanmean",
]

ALPHA = 0.05  # one-sided significance level of every comparison across seeds


@dataclass(frozen=True)
class Claim:
    id: str
    claim: str
    measured: dict[str, Any]
    passed: bool
    note: str = ""
    #: the one or two numbers that decide the verdict (shown first in reports)
    deciding: dict[str, Any] = field(default_factory=dict)
    #: the rule in words, with its numbers; whose thresholds it uses ("paper" or "ours"); the
    #: sha256 of the claims registry that judged it (:mod:`.verdicts`)
    rule: str = ""
    source: str = ""
    registry_sha256: str = ""

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["passed"] = bool(d["passed"])
        for key in ("deciding", "rule", "source", "registry_sha256"):
            if not d[key]:
                del d[key]  # a claim judged outside a registry names none of them
        return d


def write_claims(path: str | Path, claims: Iterable[Claim]) -> Path:
    return atomic_write_json(path, [c.to_dict() for c in claims])


def read_claims(path: str | Path) -> list[Claim]:
    data = json.loads(Path(path).read_text(encoding="utf-8"))
    return [
        Claim(
            d["id"],
            d["claim"],
            d["measured"],
            bool(d["passed"]),
            d.get("note", ""),
            d.get("deciding", {}),
            d.get("rule", ""),
            d.get("source", ""),
            d.get("registry_sha256", ""),
        )
        for d in data
    ]


def nanmean(values: Sequence[float] | np.ndarray) -> float | None:
    """Mean of the defined values; None (JSON null) when none is defined."""
    v = np.asarray(values, dtype=np.float64)
    return float(v[~np.isnan(v)].mean()) if np.any(~np.isnan(v)) else None

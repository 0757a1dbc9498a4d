"""Claims, measured: each paper claim becomes a check that computes its numbers and can fail.

``claims.json`` is a list of objects with keys ``id``, ``claim``, ``measured``, ``passed``
(and ``note``); a claim judged by a claims registry (:mod:`.verdicts`) also has ``rule``,
``source`` and ``registry_sha256``. Statistics: a one-sided Mann-Whitney U test for "A > B"
across seeds, and a bootstrap interval for a mean or a difference of means. ``ALPHA`` is every
study's one-sided significance level.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..runs.atomic import atomic_write_json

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


def mann_whitney_greater(a: Sequence[float], b: Sequence[float]) -> dict[str, float]:
    """Is A stochastically greater than B? U statistic, one- and two-sided p-values.

    With fewer than two values on a side no test is possible: p-values are NaN.
    """
    from scipy import stats

    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    out = {
        "n_a": int(a.size),
        "n_b": int(b.size),
        "mean_a": float(a.mean()) if a.size else float("nan"),
        "mean_b": float(b.mean()) if b.size else float("nan"),
    }
    if a.size < 2 or b.size < 2 or (np.ptp(np.concatenate([a, b])) == 0):
        out.update(u=float("nan"), p_greater=float("nan"), p_two_sided=float("nan"))
        return out
    one = stats.mannwhitneyu(a, b, alternative="greater")
    two = stats.mannwhitneyu(a, b, alternative="two-sided")
    out.update(u=float(one.statistic), p_greater=float(one.pvalue), p_two_sided=float(two.pvalue))
    return out


def bootstrap_ci(
    values: Sequence[float],
    rng: np.random.Generator,
    *,
    other: Sequence[float] | None = None,
    n_boot: int = 4000,
    level: float = 0.95,
) -> dict[str, float]:
    """Percentile bootstrap interval of mean(values) (or mean(values) - mean(other))."""
    a = np.asarray(values, dtype=np.float64)
    b = None if other is None else np.asarray(other, dtype=np.float64)
    est = a.mean() - (b.mean() if b is not None else 0.0)
    if a.size < 2 or (b is not None and b.size < 2):
        return {"estimate": float(est), "low": float("nan"), "high": float("nan")}
    ia = rng.integers(0, a.size, size=(n_boot, a.size))
    boots = a[ia].mean(axis=1)
    if b is not None:
        ib = rng.integers(0, b.size, size=(n_boot, b.size))
        boots = boots - b[ib].mean(axis=1)
    lo, hi = np.quantile(boots, [(1 - level) / 2, 1 - (1 - level) / 2])
    return {"estimate": float(est), "low": float(lo), "high": float(hi)}


def nanmean(values: Sequence[float] | np.ndarray) -> float | None:
    """Mean of the defined values; None (JSON null) when none is defined."""
    v = np.asarray(values, dtype=np.float64)
    return float(v[~np.isnan(v)].mean()) if np.any(~np.isnan(v)) else None

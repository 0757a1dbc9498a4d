"""The changing-environment claims read for a quality-diversity search (the strong variants).

The paper's changing-order and convergence claims read the GA's population mean (Fig. 6). A
quality-diversity search (MAP-Elites, CMA-ME) has no population that converges: its metrics'
``mean`` is the mean of an archive of elites, one per behaviour cell, so it measures how the
cells are filled, and the FFNN's map has other axes than the GRNN's and LRNN's (in-order visits
x alternation against the state units x alternation). Compared across brains it would answer
nothing. So under such a search:

- **changing-order** compares what each search reports: every seed's reported genome on its
  200 confirmation episodes (never used to choose or tune anything), one-sided Mann-Whitney,
  LRNN > GRNN and GRNN > FFNN. The archive's final mean is kept in the measurements.
- **convergence** reads the rise of the archive's best (each elite's mean over its re-scored
  episodes) as a share of each run's own length: FFNN's median t90 within 20 % of the run,
  LRNN's later, LRNN ending best (by the changing-order numbers), and less than 15 % of the
  rise in the last 20 % of the run: the paper's rule, with the run's length in place of its
  100 generations. Only the generations in the paper's world count (a late training stage
  rebuilds the archive in another world, and its best drops there), and a best that ends no
  higher than it began has no rise to time: it is left out of the medians, and counted.

The rules themselves are data (``claims.toml``); this module only measures. docs/fidelity.md
records the reading and that it was written after four seeds of the changing GRNN had been
run under the strong search (docs/forks.md counts it); it is fixed for the evaluation seeds.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...evolution import ALGORITHMS
from ...evolution.base import QualityDiversity
from .readings import t_rise

__all__ = ["archive_search", "archive_order_and_rise"]


def archive_search(R: dict[str, list[dict[str, Any]]], arms: tuple[str, ...]) -> bool:
    """Whether the runs of ``arms`` searched with an archive of elites (a quality-diversity
    algorithm, told behaviour descriptors) rather than a population."""
    algos = {r["config"].run.algorithm for a in arms for r in R.get(a, [])}
    return bool(algos) and all(issubclass(ALGORITHMS[a][1], QualityDiversity) for a in algos)


def _paper_world_curve(r: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """(generations, archive best) while the run searched the paper's world: a run whose
    training stage starts late (``training.from_generation``, strong-stage and strong-pool)
    rebuilds its archive in another world from there, and its best drops with it."""
    gen, best = r["metrics"]["generation"], r["metrics"]["best"]
    start = int(getattr(r["config"].sections.get("training"), "from_generation", 0) or 0)
    if start > 0:
        keep = gen < start
        gen, best = gen[keep], best[keep]
    return gen, best


def _rise(r: dict[str, Any]) -> tuple[float, float]:
    """(t90 as a share of the run's generations in the paper's world, share of the rise in
    their last 20 %); NaN for a best that ends where it began or lower (re-scoring washes
    out a lucky start): no rise to time."""
    gen, curve = _paper_world_curve(r)
    if curve.size < 2 or curve[-1] <= curve[0]:
        return float("nan"), float("nan")
    rise = float(curve[-1] - curve[0])
    late = float((curve[-1] - curve[gen >= 0.8 * gen[-1]][0]) / rise)
    return t_rise(curve, gen) / max(float(gen[-1]), 1.0), late


def _median(values: list[float]) -> float:
    v = np.asarray(values, dtype=np.float64)
    v = v[~np.isnan(v)]
    return float(np.median(v)) if v.size else float("nan")


def archive_order_and_rise(runs: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    """changing.order_fitness (each seed's reported genome on its confirmation episodes) and
    the rise times of the archive's best (module docstring), by brain."""
    out: dict[str, Any] = {}
    late = []
    for b, v in runs.items():
        rises = [_rise(r) for r in v]
        t90 = np.array([t for t, _ in rises])
        out[f"changing.order_fitness.{b}"] = np.array([r["confirm"]["fitness"] for r in v])
        out[f"changing.final_archive_mean.{b}"] = np.array([r["metrics"]["mean"][-1] for r in v])
        out[f"changing.t90_share.{b}"] = t90
        out[f"changing.t90_share_median.{b}"] = _median(t90.tolist())
        out[f"changing.runs_without_rise.{b}"] = int(np.isnan(t90).sum())
        late += [x for _, x in rises]
    # a NaN (no run of a brain rose) fails every comparison, so the claim with it
    out["changing.late_rise_share_median"] = _median(late)
    return out

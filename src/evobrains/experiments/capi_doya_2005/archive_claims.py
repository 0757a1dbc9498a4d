"""The changing-environment claims read for a quality-diversity search (the strong variants).

The paper's changing-order and convergence claims read the GA's population mean (Fig. 6). A
quality-diversity search (MAP-Elites, CMA-ME) has no population that converges: its metrics'
``mean`` is the mean of an archive of elites, one per behaviour cell, so it measures how the
cells are filled, and the FFNN's map has other axes than the GRNN's and LRNN's (in-order visits
x alternation against the state units x alternation). Compared across brains it would answer
nothing. So under such a search:

- **changing-order** compares what each search reports: every seed's reported genome on the
  test episodes (the same numbers as remeasured.json), one-sided Mann-Whitney, LRNN > GRNN and
  GRNN > FFNN, both p < ALPHA. The archive's final mean is kept in the measurements.
- **convergence** reads the rise of the archive's best (each elite's mean over its re-scored
  episodes) as a share of each run's own length: FFNN's median t90 within 20 % of the run,
  LRNN's later, LRNN ending best (by the changing-order numbers), and less than 15 % of the
  rise in the last 20 % of the run: the paper's rule, with the run's length in place of its
  100 generations. Only the generations in the paper's world count (a late training stage
  rebuilds the archive in another world, and its best drops there), and a best that ends no
  higher than it began has no rise to time: it is left out of the medians, and counted.

docs/fidelity.md records the choice; it was made in session 18, when only four seeds of one
of the three arms (the changing GRNN) had been run under the strong search.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...evolution import ALGORITHMS
from ..claims import ALPHA, Claim, mann_whitney_greater
from .readings import BRAINS, t_rise

__all__ = ["archive_search", "archive_changing_claims"]


def archive_search(R: dict[str, list[dict[str, Any]]], arms: tuple[str, ...]) -> bool:
    """Whether the runs of ``arms`` searched with an archive of elites (an algorithm that
    wants behaviour descriptors) rather than a population."""
    algos = {r["config"].run.algorithm for a in arms for r in R.get(a, [])}
    return bool(algos) and all(getattr(ALGORITHMS[a][1], "wants_descriptors", False) for a in algos)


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


def archive_changing_claims(R: dict[str, list[dict[str, Any]]]) -> list[Claim]:
    """changing-order and convergence for a quality-diversity search (module docstring)."""
    runs = {b: R[f"changing-{b}"] for b in BRAINS}
    fit = {b: np.array([r["stats"]["fitness"] for r in v]) for b, v in runs.items()}
    archive_mean = {b: [float(r["metrics"]["mean"][-1]) for r in v] for b, v in runs.items()}
    lg = mann_whitney_greater(fit["lrnn"], fit["grnn"])
    gf = mann_whitney_greater(fit["grnn"], fit["ffnn"])
    order = Claim(
        "changing-order",
        "Changing environment: final average fitness LRNN > GRNN > FFNN (Fig. 6, sec. 4.2).",
        {
            "reading": "archive search: the reported genomes on the test episodes",
            "remeasured_fitness": {b: v.tolist() for b, v in fit.items()},
            "lrnn_gt_grnn": lg,
            "grnn_gt_ffnn": gf,
            "best_remeasured_mean": {b: float(v.mean()) for b, v in fit.items()},
            "final_archive_mean": archive_mean,
        },
        bool(lg["p_greater"] < ALPHA and gf["p_greater"] < ALPHA),
        "a quality-diversity search has an archive of elites over behaviour cells, not a "
        "population (its mean measures the cells filled, on maps that differ between brains): "
        "each seed's reported genome on the test episodes, one-sided Mann-Whitney U, both "
        f"p < {ALPHA}",
    )
    rises = {b: [_rise(r) for r in v] for b, v in runs.items()}
    t90 = {b: [t for t, _ in v] for b, v in rises.items()}
    med = {b: _median(v) for b, v in t90.items()}
    late = _median([x for v in rises.values() for _, x in v])
    ends_best = bool(fit["lrnn"].mean() > max(fit["ffnn"].mean(), fit["grnn"].mean()))
    # a NaN (no run of a brain rose) fails every comparison, so the claim with it
    passed = med["ffnn"] <= 0.2 and med["lrnn"] > med["ffnn"] and ends_best and late < 0.15
    convergence = Claim(
        "convergence",
        "FFNN's average fitness rises fastest and converges within about 20 generations; "
        "LRNN rises slowest but ends best; the GA converges after about 80 generations "
        "(sec. 4.2).",
        {
            "reading": "archive search: the archive's best, as a share of each run",
            "t90_share_of_run": t90,
            "runs_without_rise": {b: int(np.isnan(v).sum()) for b, v in t90.items()},
            "t90_median": med,
            "lrnn_ends_best": ends_best,
            "share_of_rise_after_80pct_of_run": late,
        },
        bool(passed),
        "t90: the share of the run (its generations in the paper's world) by which the "
        "archive's best has covered 90 % of its rise, medians over the runs whose best rose; "
        "passes when FFNN's median t90 <= 0.2, LRNN's is later, LRNN's reported genomes "
        "score highest on the test episodes and less than 15 % of the rise comes in the last "
        "20 % of the run",
    )
    return [order, convergence]

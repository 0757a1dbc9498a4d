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
  100 generations.

docs/fidelity.md records the choice; it was made before the three arms' runs were read.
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


def _rise(curve: np.ndarray, generations: np.ndarray) -> tuple[float, float]:
    """(t90 as a share of the run, share of the rise in its last 20 %)."""
    length = max(float(generations[-1]), 1.0)
    rise = max(float(curve[-1] - curve[0]), 1e-9)
    late = float((curve[-1] - curve[generations >= 0.8 * generations[-1]][0]) / rise)
    return t_rise(curve, generations) / length, late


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
    rises = {b: [_rise(r["metrics"]["best"], r["metrics"]["generation"]) for r in v]
             for b, v in runs.items()}  # fmt: skip
    t90 = {b: [t for t, _ in v] for b, v in rises.items()}
    med = {b: float(np.median(v)) for b, v in t90.items()}
    late = float(np.median([x for v in rises.values() for _, x in v]))
    ends_best = bool(fit["lrnn"].mean() > max(fit["ffnn"].mean(), fit["grnn"].mean()))
    passed = med["ffnn"] <= 0.2 and med["lrnn"] > med["ffnn"] and ends_best and late < 0.15
    convergence = Claim(
        "convergence",
        "FFNN's average fitness rises fastest and converges within about 20 generations; "
        "LRNN rises slowest but ends best; the GA converges after about 80 generations "
        "(sec. 4.2).",
        {
            "reading": "archive search: the archive's best, as a share of each run",
            "t90_share_of_run": t90,
            "t90_median": med,
            "lrnn_ends_best": ends_best,
            "share_of_rise_after_80pct_of_run": late,
        },
        bool(passed),
        "t90: the share of the run by which the archive's best has covered 90 % of its rise; "
        "passes when FFNN's median t90 <= 0.2, LRNN's is later, LRNN's reported genomes "
        "score highest on the test episodes and less than 15 % of the rise comes in the last "
        "20 % of the run",
    )
    return [order, convergence]

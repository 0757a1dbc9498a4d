"""MAP-Elites with Iso+LineDD variation and archive re-evaluation, for deceptive, noisy tasks.

Mouret, J.-B. & Clune, J. (2015). Illuminating search spaces by mapping elites. arXiv:1504.04909.
Vassiliades, V. & Mouret, J.-B. (2018). Discovering the elite hypervolume by leveraging
interspecies correlation (Iso+LineDD). GECCO '18.

The archive is a grid over behaviour descriptors, each in [0, 1]; a cell keeps the fittest
genome whose descriptors fall in it. A generation asks for ``population`` rows: children
``x_i + iso_sigma * range * N(0, I) + line_sigma * (x_j - x_i) * N(0, 1)`` for two elites
drawn uniformly, clipped to the genome's box, and re-scores of elites. With ``gene_rate``
< 1 the isotropic step touches only that share of the genes (a sparse mutation). With
``zero_rate`` > 0 that share of the touched genes is set to 0 instead, clipped to the box
(connection removal: a Gaussian step almost never lands on 0, so without it a network can
only get denser). With ``focus_share`` > 0, that share of the children is bred from the elites
whose descriptor ``focus_axis`` is at least ``focus_min`` (and, with ``focus_second_axis``,
that one at least ``focus_second_min``) when there are any: uniform
selection over a map gives the few cells of a rare behaviour (Capi & Doya's controllers that
alternate at the nest) a few children a generation, too few to make them fit. A child
enters its cell when the cell is empty or the child is fitter.
Stepping stones the objective alone would discard (for Capi & Doya's foraging: controllers
that alternate at the nest but score little, or store the sequence's phase before they use
it) stay in the archive, so the search can climb from them.

Noisy fitness keeps lucky elites (a child scored on a few lucky episodes beats the true
best of its cell). With ``reevaluate`` > 0, that share of each generation's rows re-scores
random elites on fresh episodes; an elite's fitness is then the mean of all its scores, so
luck washes out of the cells that matter.

``tell(fitness, descriptors)``: the algorithm needs the descriptors (a ``QualityDiversity``);
the problem gives them (``evaluate_descriptors``). State is plain arrays plus the
generator's state, so a run resumes bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import Interval, param
from .archive import ArchiveParams, ArchiveSearch

__all__ = ["MapElitesParams", "MapElites"]


@dataclass(frozen=True)
class MapElitesParams(ArchiveParams):
    """The ``[map_elites]`` table."""

    # bounded far above any useful step (a child is clipped to the box anyway) so that the
    # step times a gene's range stays finite
    iso_sigma: float = param(
        0.01, Interval(float, 0, 100), "isotropic mutation sd, as a share of each gene's range"
    )
    line_sigma: float = param(
        0.2, Interval(float, 0, 100), "sd of the step along the line to another elite"
    )
    gene_rate: float = param(
        1.0,
        Interval(float, 0, 1, closed="right"),
        "share of genes the isotropic step touches (1: all, as Iso+LineDD; small: sparse)",
    )
    zero_rate: float = param(
        0.0,
        Interval(float, 0, 1),
        "share of the touched genes set to 0 (clipped to the box) instead of stepped: "
        "connection removal, so networks can get sparser as well as denser",
    )
    focus_share: float = param(
        0.0,
        Interval(float, 0, 1),
        "share of the children bred from elites whose descriptor focus_axis is >= focus_min "
        "(0: every parent drawn uniformly from the archive)",
    )
    focus_axis: int = param(0, Interval(int, 0, 2), "the descriptor axis focus reads (0-based)")
    focus_min: float = param(0.8, Interval(float, 0, 1), "the focused parents' minimum value")
    focus_second_axis: int = param(
        -1,
        Interval(int, -1, 2),
        "a second descriptor axis the focused parents must reach focus_second_min on as well "
        "(-1: none)",
    )
    focus_second_min: float = param(
        0.8, Interval(float, 0, 1), "the focused parents' minimum on focus_second_axis"
    )

    def _check_fields(self) -> None:
        super()._check_fields()
        for name in ("focus_axis", "focus_second_axis"):
            axis = getattr(self, name)
            if self.focus_share > 0 and axis >= self.descriptors:
                self._fail(name, axis, f"an axis below descriptors ({self.descriptors})")
        if self.focus_second_axis == self.focus_axis:
            self._fail("focus_second_axis", self.focus_second_axis,
                       f"-1 or an axis other than focus_axis ({self.focus_axis})")  # fmt: skip


class MapElites(ArchiveSearch):
    """Ask/tell MAP-Elites (Iso+LineDD). Maximises fitness; ``population`` is the number of
    rows asked per generation, ``generations`` the number of generations after the first."""

    name = "map_elites"

    def _children(self, n: int) -> np.ndarray:
        p, rng, filled = self.params, self.rng, self.archive.filled
        if p.focus_share > 0.0:  # drawn only when asked: focus_share = 0 keeps the stream
            d = self.archive.descriptors[filled]
            keep = d[:, p.focus_axis] >= p.focus_min
            if p.focus_second_axis >= 0:
                keep &= d[:, p.focus_second_axis] >= p.focus_second_min
            rare = filled[keep]
            k = int(round(p.focus_share * n)) if rare.size else 0
            first = np.concatenate([rare[rng.integers(rare.size, size=k)],
                                    filled[rng.integers(filled.size, size=n - k)]])  # fmt: skip
        else:
            first = filled[rng.integers(filled.size, size=n)]
        a = self.archive.genomes[first]
        b = self.archive.genomes[filled[rng.integers(filled.size, size=n)]]
        span = self.layout.high - self.layout.low
        iso = rng.standard_normal(a.shape) * (p.iso_sigma * span)
        touched = None
        if p.gene_rate < 1.0:  # sparse steps keep most of an elite's logic intact
            touched = rng.random(a.shape) < p.gene_rate
            iso *= touched
        line = rng.standard_normal((n, 1)) * p.line_sigma * (b - a)
        child = a + iso + line
        if p.zero_rate > 0.0:  # drawn only when asked: zero_rate = 0 keeps the stream
            zero = rng.random(a.shape) < p.zero_rate
            if touched is not None:
                zero &= touched
            child[zero] = 0.0
        return np.clip(child, self.layout.low, self.layout.high)

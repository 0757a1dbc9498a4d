"""Genome layouts: the shared vocabulary of brains and algorithms.

A genome is one row of real numbers; a population is an ``(N, G)`` float64 array. A
:class:`GenomeLayout` names the slices of a row (``Segment``), gives every gene its bounds,
says which genes are *structural* (reals decoded with ``ceil`` and clamped to an integer
range, e.g. the number of hidden units) and, through ``active``, which genes the phenotype
actually uses, so that mutation can be told to touch only functional genes
(Capi & Doya 2005, sec. 2.2).

Brains build layouts; algorithms read ``low``, ``high`` and ``active_mask``; neither imports
the other.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Genomes", "Fitness", "Segment", "StructureKey", "GenomeLayout", "check_genomes"]

Genomes = np.ndarray  # (N, G) float64
Fitness = np.ndarray  # (N,) float64


@dataclass(frozen=True)
class Segment:
    """A named, contiguous block of genes.

    ``shape`` is the block's logical shape (``(7, 5)`` for a 7x5 weight matrix stored row
    major). ``int_range=(lo, hi)`` marks a structural segment: genes are decoded as
    ``clip(ceil(x), lo, hi)``; give it bounds ``(lo - 1, hi)`` so that every integer is equally
    likely under a uniform draw.
    """

    name: str
    shape: tuple[int, ...]
    low: float
    high: float
    int_range: tuple[int, int] | None = None
    help: str = ""

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"segment name {self.name!r} must be an identifier")
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.low < self.high):
            raise ValueError(f"segment {self.name}: bounds must satisfy low < high")
        if self.int_range is not None and self.int_range[0] > self.int_range[1]:
            raise ValueError(f"segment {self.name}: int_range must be (lo, hi) with lo <= hi")


# (layout, limit) -> GenomeLayout.mask_table's result, shared by equal layouts
_MASK_TABLES: dict = {}

ActiveFn = Callable[["GenomeLayout", np.ndarray], np.ndarray]


@dataclass(frozen=True)
class StructureKey:
    """What a functional-gene mask depends on, as a layout's ``active_key``: the unit counts
    of the structural segments ``counts`` (``clip(ceil(x), lo, hi)``, as ``decode_int``) and
    which genes of segment ``flags`` are >= 0.5. Declared rather than computed, so that the
    masks can be tabulated once (:meth:`GenomeLayout.mask_table`) for compiled operators."""

    counts: tuple[str, ...]
    flags: str = ""

    def plan(self, lay: GenomeLayout) -> tuple:
        """((gene, lo, hi) per count, the flag genes' slice or None), found once per layout."""
        plan = lay._memo.get(self)
        if plan is None:
            genes = tuple((lay.slice(n).start, *lay.segment(n).int_range) for n in self.counts)
            plan = lay._memo[self] = (genes, lay.slice(self.flags) if self.flags else None)
        return plan

    def __call__(self, lay: GenomeLayout, row: np.ndarray) -> tuple:
        """The key of one genome ``row`` (G,), in plain Python: asked once per operator call."""
        genes, flag_genes = self.plan(lay)
        values = row.tolist()
        key = [min(max(math.ceil(values[i]), lo), hi) for i, lo, hi in genes]
        if flag_genes is not None:
            key.extend(v >= 0.5 for v in values[flag_genes])
        return tuple(key)


@dataclass(frozen=True)
class GenomeLayout:
    """Segments in order, with per-gene bounds and an optional functional-gene rule.

    ``active(layout, genomes) -> (N, G) bool`` says which genes the phenotype of each row
    uses; without it every gene is functional. ``active_key(layout, row) -> tuple``, when
    given, is what the mask of one genome ``row`` (G,) depends on (its decoded structural
    genes): one-row masks are then cached by it, since GAOT's operators ask for one row's
    mask per call and the same few structures recur.
    """

    segments: tuple[Segment, ...]
    active: ActiveFn | None = None
    name: str = ""
    active_key: Callable[[GenomeLayout, np.ndarray], tuple] | None = None
    _slices: dict = field(init=False, repr=False, compare=False)
    _bounds: tuple = field(init=False, repr=False, compare=False)
    _masks: dict = field(init=False, repr=False, compare=False, default_factory=dict)
    # what helpers derive from the segments once and read per call (brains' structure keys)
    _memo: dict = field(init=False, repr=False, compare=False, default_factory=dict)

    def __post_init__(self) -> None:
        names = [s.name for s in self.segments]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate segment names in {names}")
        slices, start = {}, 0
        for s in self.segments:
            slices[s.name] = slice(start, start + s.size)
            start += s.size
        object.__setattr__(self, "_slices", slices)
        # built once: the operators clip every child to them (read-only, so shared safely)
        lo = np.concatenate([np.full(s.size, s.low, dtype=np.float64) for s in self.segments])
        hi = np.concatenate([np.full(s.size, s.high, dtype=np.float64) for s in self.segments])
        lo.flags.writeable = hi.flags.writeable = False
        object.__setattr__(self, "_bounds", (start, lo, hi))

    # -- shape and bounds ---------------------------------------------------------------
    @property
    def size(self) -> int:
        return self._bounds[0]

    @property
    def low(self) -> np.ndarray:
        """(G,) lower bounds, read-only."""
        return self._bounds[1]

    @property
    def high(self) -> np.ndarray:
        """(G,) upper bounds, read-only."""
        return self._bounds[2]

    @property
    def names(self) -> list[str]:
        return [s.name for s in self.segments]

    def segment(self, name: str) -> Segment:
        for s in self.segments:
            if s.name == name:
                return s
        raise KeyError(f"no segment {name!r}; segments: {', '.join(self.names)}")

    def slice(self, name: str) -> slice:
        self.segment(name)
        return self._slices[name]

    # -- reading genomes ----------------------------------------------------------------
    def get(self, genomes: np.ndarray, name: str) -> np.ndarray:
        """The segment of every row, shaped ``(N, *shape)`` (or ``shape`` for one row)."""
        g = np.asarray(genomes)
        seg = self.segment(name)
        block = g[..., self._slices[name]]
        return block.reshape(g.shape[:-1] + seg.shape)

    def decode_int(self, genomes: np.ndarray, name: str) -> np.ndarray:
        """A structural segment as integers: ``clip(ceil(x), lo, hi)``."""
        seg = self.segment(name)
        if seg.int_range is None:
            raise ValueError(f"segment {name!r} is not structural")
        lo, hi = seg.int_range
        return np.clip(np.ceil(self.get(genomes, name)), lo, hi).astype(np.int64)

    def active_mask(self, genomes: np.ndarray) -> np.ndarray:
        """``(N, G)`` bool: the genes each row's phenotype uses."""
        g = np.atleast_2d(np.asarray(genomes, dtype=np.float64))
        if self.active is None:
            return np.ones(g.shape, dtype=bool)
        if self.active_key is not None and g.shape[0] == 1:
            key = self.active_key(self, g[0])
            hit = self._masks.get(key)
            if hit is None:
                if len(self._masks) >= 4096:
                    self._masks.clear()
                hit = self._masks[key] = self._compute_mask(g)
            return hit.copy()
        return self._compute_mask(g)

    def mask_table(self, limit: int = 1 << 16) -> tuple | None:
        """Every functional-gene mask the layout has, for compiled operators: ``(table,
        genes, lo, hi, flag_start, flag_count)``, ``table`` (K, G) bool indexed by the mixed
        radix of a row's :class:`StructureKey` (counts first, each ``count - lo`` in base
        ``hi - lo + 1``, then one bit per flag gene, first the most significant); ``genes``,
        ``lo``, ``hi`` (C,) int64 the count genes and their ranges. None without a mask, with
        an ``active_key`` that is not a :class:`StructureKey`, or with more than ``limit``
        masks."""
        key = self.active_key
        if self.active is None or not isinstance(key, StructureKey):
            return None
        # equal layouts (the same segments, rule and key) have the same table: every run of
        # a process builds its own layout, and tabulating costs about 10 ms for the LRNN
        hit = self._memo.get(("mask_table", limit)) or _MASK_TABLES.get((self, limit))
        if hit is not None:
            self._memo[("mask_table", limit)] = hit
            return hit
        genes, flag_genes = key.plan(self)
        radix = [hi - lo + 1 for _, lo, hi in genes]
        n_flags = 0 if flag_genes is None else flag_genes.stop - flag_genes.start
        size = math.prod(radix) << n_flags
        if size > limit:
            return None
        rows = np.repeat(np.clip(0.0, self.low, self.high)[None, :], size, axis=0)
        index = np.arange(size)
        rest = index >> n_flags
        for (g, lo, _), r in zip(reversed(genes), reversed(radix)):
            rows[:, g] = lo + rest % r  # ceil of an integer is itself
            rest //= r
        for b in range(n_flags):
            rows[:, flag_genes.start + b] = (index >> (n_flags - 1 - b)) & 1
        for r in range(size):  # each row reads back as its own index
            k = key(self, rows[r])
            at = 0
            for c, (_, lo, _) in enumerate(genes):
                at = at * radix[c] + k[c] - lo
            for bit in k[len(genes) :]:
                at = at * 2 + int(bit)
            if at != r:
                raise ValueError(f"mask_table: row {r} reads back as key {k} (index {at})")
        gi, lo, hi = (np.array([v[c] for v in genes], dtype=np.int64) for c in range(3))
        out = (self._compute_mask(rows), gi, lo, hi, flag_genes.start if n_flags else 0,
               n_flags)  # fmt: skip
        self._memo[("mask_table", limit)] = out
        if len(_MASK_TABLES) >= 64:
            _MASK_TABLES.clear()
        _MASK_TABLES[(self, limit)] = out
        return out

    def _compute_mask(self, g: np.ndarray) -> np.ndarray:
        mask = np.asarray(self.active(self, g), dtype=bool)
        if mask.shape != g.shape:
            raise ValueError(f"active mask has shape {mask.shape}, expected {g.shape}")
        return mask

    def random(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` genomes, every gene uniform in its bounds (GAOT's initialisation)."""
        lo, hi = self.low, self.high
        return lo + rng.random((n, self.size)) * (hi - lo)

    def describe(self) -> list[dict]:
        """One dict per segment (name, start, stop, shape, bounds): for docs and best.json."""
        out = []
        for s in self.segments:
            sl = self._slices[s.name]
            out.append(
                {
                    "name": s.name,
                    "start": sl.start,
                    "stop": sl.stop,
                    "shape": list(s.shape),
                    "low": s.low,
                    "high": s.high,
                    "int_range": list(s.int_range) if s.int_range else None,
                    "help": s.help,
                }
            )
        return out


def check_genomes(
    genomes: object, layout: GenomeLayout | int, *, what: str = "genomes"
) -> np.ndarray:
    """A C-contiguous (N, G) float64 copy-or-view; clear errors on wrong shape or NaN/inf."""
    size = layout if isinstance(layout, int) else layout.size
    g = np.asarray(genomes, dtype=np.float64)
    if g.ndim == 1:
        g = g[None, :]
    if g.ndim != 2 or g.shape[1] != size:
        raise ValueError(
            f"{what}: got shape {tuple(np.shape(genomes))}; allowed: (N, {size}) for this layout"
        )
    if not np.all(np.isfinite(g)):
        bad = np.argwhere(~np.isfinite(g))[0]
        raise ValueError(
            f"{what}: row {bad[0]} gene {bad[1]} is {g[bad[0], bad[1]]}; allowed: finite numbers"
        )
    return np.ascontiguousarray(g)


def concat_masks(parts: Sequence[np.ndarray]) -> np.ndarray:
    """Join per-segment (N, size) masks into one (N, G) mask."""
    return np.concatenate([np.asarray(p, dtype=bool) for p in parts], axis=1)

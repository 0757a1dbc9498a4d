"""LRNN: a hidden layer plus binary memory units with self-excitation and lateral
inhibition (Capi & Doya 2005, sec. 2.1, Fig. 1c, eq. 3; genome Fig. 2c).

Genome (147 genes for 7 inputs, 2 outputs, at most 5 hidden and 5 memory units)::

    w_ih         n_in x H   input -> hidden, [-10, 10]                   (genes 0-34)
    w_ho         H x n_out  hidden -> output, [-10, 10]                  (35-44)
    w_im         n_in x M   input -> memory, [-10, 10]                   (45-79)
    mem_self     M          memory i -> i (self-excitation), [0, 10]     (80-84)
    mem_lateral  M(M-1)     memory j -> i, j != i (lateral inhibition),  (85-104)
                            [-10, 0], row-major over (j, i) skipping j == i
    w_mh         M x H      memory -> hidden, [-10, 10]                  (105-129)
    thresh       M          memory thresholds, [0, 1] (eq. 3)            (130-134)
    m0           M          initial memory states, [0, 1], >= 0.5 -> 1   (135-139)
    connect      M          >= 0.5: unit i has self and lateral links    (140-144)
    n_hidden     1          structural: ceil -> 1..H                     (145)
    n_memory     1          structural: ceil -> 1..M                     (146)

The paper's "25 memory-to-output" weights cannot be 25 with 2 outputs; 25 = 5 x 5 fits
memory -> hidden, so memory feeds the hidden layer (docs/fidelity.md). A lateral
link j -> i exists when both units are connected ("one unit was not interconnected",
sec. 4.2). Memory updates before the hidden layer, which reads the new memory.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from ..genome import GenomeLayout, Segment, StructureKey, concat_masks
from ._common import (
    WEIGHT_RANGE,
    Packing,
    feedforward_decode,
    feedforward_masks,
    hidden_units,
    threshold_input,
    unit_mask,
)

__all__ = ["layout", "decode", "pack", "pack_reference", "USES_CONTEXT", "USES_MEMORY",
           "lateral_pairs"]  # fmt: skip

USES_CONTEXT = False
USES_MEMORY = True


def lateral_pairs(M: int) -> np.ndarray:
    """(M(M-1), 2) (from j, to i) of the ``mem_lateral`` genes, in gene order."""
    pairs = [(j, i) for j in range(M) for i in range(M) if i != j]
    return np.array(pairs, dtype=np.int64).reshape(-1, 2)  # (0, 2) for one unit


def layout(n_inputs: int = 7, n_outputs: int = 2, *, max_hidden: int = 5,
           max_memory: int = 5) -> GenomeLayout:  # fmt: skip
    H, M, W = max_hidden, max_memory, WEIGHT_RANGE
    segs = (
        Segment("w_ih", (n_inputs, H), -W, W, help="input -> hidden weights"),
        Segment("w_ho", (H, n_outputs), -W, W, help="hidden -> output weights"),
        Segment("w_im", (n_inputs, M), -W, W, help="input -> memory weights"),
        Segment("mem_self", (M,), 0.0, W, help="memory self-excitation weights"),
        Segment("mem_lateral", (M * (M - 1),), -W, 0.0, help="lateral inhibition j -> i"),
        Segment("w_mh", (M, H), -W, W, help="memory -> hidden weights"),
        Segment("thresh", (M,), 0.0, 1.0, help="memory thresholds (eq. 3)"),
        Segment("m0", (M,), 0.0, 1.0, help="initial memory states (>= 0.5 -> 1)"),
        Segment("connect", (M,), 0.0, 1.0, help=">= 0.5: self and lateral connections"),
        Segment("n_hidden", (1,), 0.0, float(H), int_range=(1, H), help="hidden units"),
        Segment("n_memory", (1,), 0.0, float(M), int_range=(1, M), help="memory units"),
    )
    return GenomeLayout(segs, active=_active, name="lrnn", active_key=_active_key)


def _units(lay: GenomeLayout, g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(N, H) used hidden, (N, M) used memory, (N, M) used and connected memory."""
    M = lay.segment("n_memory").int_range[1]
    hid = hidden_units(lay, g)
    mem = unit_mask(lay.decode_int(g, "n_memory")[:, 0], M)
    con = mem & (lay.get(g, "connect") >= 0.5)
    return hid, mem, con


# what _active reads: unit counts and which memory units are connected
_active_key = StructureKey(("n_hidden", "n_memory"), "connect")


def _active(lay: GenomeLayout, g: np.ndarray) -> np.ndarray:
    n = g.shape[0]
    hid, mem, con = _units(lay, g)
    M = mem.shape[1]
    n_in = lay.segment("w_ih").shape[0]
    pairs = lateral_pairs(M)
    return concat_masks([
        *feedforward_masks(lay, hid),
        np.repeat(mem[:, None, :], n_in, axis=1).reshape(n, -1),
        con,
        con[:, pairs[:, 0]] & con[:, pairs[:, 1]],
        (mem[:, :, None] & hid[:, None, :]).reshape(n, -1),
        mem, mem, mem,
        np.ones((n, 2), dtype=bool),
    ])  # fmt: skip


def _w_mm(lay: GenomeLayout, g: np.ndarray, con: np.ndarray) -> np.ndarray:
    """(N, M, M) memory -> memory weights (from, to), zero where a link is absent."""
    n, M = con.shape
    w = np.zeros((n, M, M))
    idx = np.arange(M)
    w[:, idx, idx] = lay.get(g, "mem_self") * con
    pairs = lateral_pairs(M)
    link = con[:, pairs[:, 0]] & con[:, pairs[:, 1]]
    w[:, pairs[:, 0], pairs[:, 1]] = lay.get(g, "mem_lateral") * link
    return w


def decode(genome: np.ndarray, lay: GenomeLayout) -> dict[str, Any]:
    g = np.asarray(genome, dtype=np.float64).reshape(1, -1)
    hid, mem, con = _units(lay, g)
    nh, nm = int(hid[0].sum()), int(mem[0].sum())
    return {
        "brain": "lrnn",
        "n_hidden": nh,
        "n_memory": nm,
        "connected": con[0, :nm].copy(),
        **feedforward_decode(lay, g, nh),
        "w_im": lay.get(g, "w_im")[0][:, :nm].copy(),
        "w_mm": _w_mm(lay, g, con)[0][:nm, :nm].copy(),
        "w_mh": lay.get(g, "w_mh")[0][:nm, :nh].copy(),
        "thresh": lay.get(g, "thresh")[0][:nm].copy(),
        "m0": (lay.get(g, "m0")[0][:nm] >= 0.5).astype(np.float64),
    }


def pack(genomes: np.ndarray, lay: GenomeLayout, packing: Packing) -> np.ndarray:
    """(N, packing.size) rows for the compiled kernel, as :func:`pack_reference` makes them
    bit for bit (signed zeros too), in one compiled pass: the numpy form costs ~130 us for
    the paper GA's 20 rows a generation, 3-4 % of its run."""
    g = np.ascontiguousarray(np.atleast_2d(genomes), dtype=np.float64)
    n = g.shape[0]
    out = np.zeros((n, packing.size))
    if n == 0:
        return out
    n_in, n_out = lay.segment("w_ih").shape[0], lay.segment("w_ho").shape[1]
    H, M = lay.segment("w_ih").shape[1], lay.segment("w_im").shape[1]
    if (n_in, n_out, H, M) != (packing.n_in, packing.n_out, packing.H, packing.M):
        raise ValueError(f"packing: got {packing}; allowed: the layout's sizes "
                         f"({n_in}, {n_out}, {H}, {M})")  # fmt: skip
    starts = np.array([lay.slice(name).start for name in _GENES], dtype=np.int64)
    _pack_rows(g, starts, packing.offsets, n_in, n_out, H, M,
               lay.decode_int(g, "n_hidden")[:, 0], lay.decode_int(g, "n_memory")[:, 0],
               out)  # fmt: skip
    t = slice(packing.offsets[6], packing.offsets[7])  # thresh, then its threshold_input
    out[:, packing.offsets[9] : packing.offsets[10]] = threshold_input(out[:, t])
    return out


# the segments _pack_rows reads, in this order
_GENES = ("w_ih", "w_ho", "w_im", "mem_self", "mem_lateral", "w_mh", "thresh", "m0", "connect")


@njit(cache=True)
def _pack_rows(g: np.ndarray, s: np.ndarray, off: np.ndarray, n_in: int, n_out: int, H: int,
               M: int, n_hidden: np.ndarray, n_memory: np.ndarray,
               out: np.ndarray) -> None:  # fmt: skip
    """:func:`pack_reference`'s products in its order (a weight times its units' 1.0 or
    0.0), row by row into zeroed ``out``; ``s``: the starts of ``_GENES``, ``off``: the
    packing's offsets (``_common._PACKED``)."""
    con = np.zeros(M, np.bool_)
    for r in range(g.shape[0]):
        nh, nm = n_hidden[r], n_memory[r]
        for i in range(M):
            con[i] = i < nm and g[r, s[8] + i] >= 0.5
        for j in range(n_in):
            for k in range(H):
                out[r, off[0] + j * H + k] = g[r, s[0] + j * H + k] * (1.0 if k < nh else 0.0)
        for k in range(H):
            for o in range(n_out):
                out[r, off[3] + k * n_out + o] = g[r, s[1] + k * n_out + o] * (
                    1.0 if k < nh else 0.0
                )
        for j in range(n_in):
            for i in range(M):
                out[r, off[4] + j * M + i] = g[r, s[2] + j * M + i] * (1.0 if i < nm else 0.0)
        p = 0
        for j in range(M):  # w_mm (from j, to i): the diagonal, then lateral_pairs' order
            out[r, off[5] + j * M + j] = g[r, s[3] + j] * (1.0 if con[j] else 0.0)
            for i in range(M):
                if i != j:
                    link = 1.0 if con[j] and con[i] else 0.0
                    out[r, off[5] + j * M + i] = g[r, s[4] + p] * link
                    p += 1
        for i in range(M):
            m = 1.0 if i < nm else 0.0
            for k in range(H):
                out[r, off[2] + i * H + k] = g[r, s[5] + i * H + k] * m * (1.0 if k < nh else 0.0)
            out[r, off[6] + i] = g[r, s[6] + i] if i < nm else 2.0
            out[r, off[8] + i] = 1.0 if g[r, s[7] + i] >= 0.5 and i < nm else 0.0


def pack_reference(genomes: np.ndarray, lay: GenomeLayout, packing: Packing) -> np.ndarray:
    """The readable form of :func:`pack`, in numpy: tests hold the two equal."""
    g = np.atleast_2d(genomes)
    hid, mem, con = _units(lay, g)
    h, m = hid.astype(np.float64), mem.astype(np.float64)
    return packing.pack(
        {
            "w_ih": lay.get(g, "w_ih") * h[:, None, :],
            "w_ho": lay.get(g, "w_ho") * h[:, :, None],
            "w_im": lay.get(g, "w_im") * m[:, None, :],
            "w_mm": _w_mm(lay, g, con),
            "w_mh": lay.get(g, "w_mh") * m[:, :, None] * h[:, None, :],
            "thresh": np.where(mem, lay.get(g, "thresh"), 2.0),
            "m0": ((lay.get(g, "m0") >= 0.5) & mem).astype(np.float64),
        },
        g.shape[0],
    )

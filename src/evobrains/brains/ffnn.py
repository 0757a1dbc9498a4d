"""FFNN: one sigmoid hidden layer (Capi & Doya 2005, sec. 2.1, Fig. 1a; genome Fig. 2a).

Genome (46 genes for 7 inputs, 2 outputs, at most 5 hidden units)::

    w_ih      n_in x H   input -> hidden weights, [-10, 10]        (genes 0-34)
    w_ho      H x n_out  hidden -> output weights, [-10, 10]       (genes 35-44)
    n_hidden  1          structural: ceil -> 1..H hidden units     (gene 45)

Genes of hidden units beyond ``n_hidden`` are ignored by the phenotype and inactive for
functional mutation (sec. 2.2).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..genome import GenomeLayout, Segment, concat_masks
from ._common import (
    WEIGHT_RANGE,
    Packing,
    feedforward_decode,
    feedforward_masks,
    hidden_count_key,
    hidden_units,
    unit_mask,
)

__all__ = ["layout", "decode", "pack", "USES_CONTEXT", "USES_MEMORY"]

USES_CONTEXT = False
USES_MEMORY = False


def layout(n_inputs: int = 7, n_outputs: int = 2, *, max_hidden: int = 5,
           max_memory: int = 5) -> GenomeLayout:  # fmt: skip
    H, W = max_hidden, WEIGHT_RANGE
    segs = (
        Segment("w_ih", (n_inputs, H), -W, W, help="input -> hidden weights"),
        Segment("w_ho", (H, n_outputs), -W, W, help="hidden -> output weights"),
        Segment("n_hidden", (1,), 0.0, float(H), int_range=(1, H), help="hidden units"),
    )
    return GenomeLayout(segs, active=_active, name="ffnn", active_key=hidden_count_key)


def _active(lay: GenomeLayout, g: np.ndarray) -> np.ndarray:
    hid = hidden_units(lay, g)
    return concat_masks([*feedforward_masks(lay, hid), np.ones((g.shape[0], 1), dtype=bool)])


def decode(genome: np.ndarray, lay: GenomeLayout) -> dict[str, Any]:
    """The phenotype: unit counts and weight matrices of the used units, (from, to)."""
    g = np.asarray(genome, dtype=np.float64).reshape(1, -1)
    nh = int(lay.decode_int(g, "n_hidden")[0, 0])
    return {
        "brain": "ffnn",
        "n_hidden": nh,
        "n_memory": 0,
        **feedforward_decode(lay, g, nh),
    }


def pack(genomes: np.ndarray, lay: GenomeLayout, packing: Packing) -> np.ndarray:
    """(N, packing.size) padded rows for the compiled kernel; unused units are zeros."""
    g = np.atleast_2d(genomes)
    hid = unit_mask(lay.decode_int(g, "n_hidden")[:, 0], packing.H).astype(np.float64)
    return packing.pack(
        {
            "w_ih": lay.get(g, "w_ih") * hid[:, None, :],
            "w_ho": lay.get(g, "w_ho") * hid[:, :, None],
        },
        g.shape[0],
    )

"""GRNN: Elman's network, hidden activations copied back as context (Capi & Doya 2005,
sec. 2.1, Fig. 1b; genome Fig. 2b; Elman 1990).

Genome (76 genes for 7 inputs, 2 outputs, at most 5 hidden units)::

    w_ih      n_in x H   input -> hidden weights, [-10, 10]          (genes 0-34)
    w_ho      H x n_out  hidden -> output weights, [-10, 10]         (genes 35-44)
    w_ch      H x H      context -> hidden weights, [-10, 10]        (genes 45-69)
    h0        H          initial context values, [0, 1]              (genes 70-74)
    n_hidden  1          structural: ceil -> 1..H hidden units       (gene 75)

The context is the previous step's hidden activations; at t = 0 it is ``h0``
(docs/fidelity.md: 76 = 35 + 10 + 25 + 5 + 1).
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

USES_CONTEXT = True
USES_MEMORY = False


def layout(n_inputs: int = 7, n_outputs: int = 2, *, max_hidden: int = 5,
           max_memory: int = 5) -> GenomeLayout:  # fmt: skip
    H, W = max_hidden, WEIGHT_RANGE
    segs = (
        Segment("w_ih", (n_inputs, H), -W, W, help="input -> hidden weights"),
        Segment("w_ho", (H, n_outputs), -W, W, help="hidden -> output weights"),
        Segment("w_ch", (H, H), -W, W, help="context (previous hidden) -> hidden weights"),
        Segment("h0", (H,), 0.0, 1.0, help="initial context values"),
        Segment("n_hidden", (1,), 0.0, float(H), int_range=(1, H), help="hidden units"),
    )
    return GenomeLayout(segs, active=_active, name="grnn", active_key=hidden_count_key)


def _active(lay: GenomeLayout, g: np.ndarray) -> np.ndarray:
    n = g.shape[0]
    hid = hidden_units(lay, g)
    return concat_masks([
        *feedforward_masks(lay, hid),
        (hid[:, :, None] & hid[:, None, :]).reshape(n, -1),
        hid,
        np.ones((n, 1), dtype=bool),
    ])  # fmt: skip


def decode(genome: np.ndarray, lay: GenomeLayout) -> dict[str, Any]:
    g = np.asarray(genome, dtype=np.float64).reshape(1, -1)
    nh = int(lay.decode_int(g, "n_hidden")[0, 0])
    return {
        "brain": "grnn",
        "n_hidden": nh,
        "n_memory": 0,
        **feedforward_decode(lay, g, nh),
        "w_ch": lay.get(g, "w_ch")[0][:nh, :nh].copy(),
        "h0": lay.get(g, "h0")[0][:nh].copy(),
    }


def pack(genomes: np.ndarray, lay: GenomeLayout, packing: Packing) -> np.ndarray:
    g = np.atleast_2d(genomes)
    hid = unit_mask(lay.decode_int(g, "n_hidden")[:, 0], packing.H).astype(np.float64)
    return packing.pack(
        {
            "w_ih": lay.get(g, "w_ih") * hid[:, None, :],
            "w_ho": lay.get(g, "w_ho") * hid[:, :, None],
            "w_ch": lay.get(g, "w_ch") * hid[:, :, None] * hid[:, None, :],
            "h0": lay.get(g, "h0") * hid,
        },
        g.shape[0],
    )

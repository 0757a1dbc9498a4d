"""Brains: genome layouts, decoders and compiled steps.

``BRAINS`` maps a ``[brain] name`` to its module; each module exposes ``layout(n_inputs,
n_outputs, max_hidden=, max_memory=)``, ``decode(genome, layout) -> dict``,
``pack(genomes, layout, packing)`` and ``step`` (the compiled step the kernels run).
"""

from __future__ import annotations

from types import ModuleType

from . import elman, ffnn, lrnn
from ._common import BrainParams, Packing

__all__ = ["BRAINS", "BrainParams", "Packing", "ffnn", "elman", "lrnn"]

BRAINS: dict[str, ModuleType] = {"ffnn": ffnn, "elman": elman, "lrnn": lrnn}

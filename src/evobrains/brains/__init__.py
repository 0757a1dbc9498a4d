"""Brains: genome layouts, decoders and compiled steps.

``BRAINS`` maps a brain's name to its module, for every brain: ``ffnn``, ``grnn`` (Elman's
network; ``elman`` is accepted as an alias in configs), ``lrnn``, ``multinet`` and ``mlp``.

The Capi & Doya brains (``PACKED_BRAINS``: every module with a ``pack``) share one compiled
step over a padded *packed* row (:mod:`._common`) and the ``[brain]`` table
(:class:`BrainParams`); each of their modules exposes ``layout(n_inputs, n_outputs,
max_hidden=, max_memory=)``, ``decode(genome, layout) -> dict``, ``pack(genomes, layout,
packing)``, ``USES_CONTEXT`` and ``USES_MEMORY``. ``multinet`` (a genome of learning-rule
scalars over a fixed chaotic network, with its own params) serves the transport world; ``mlp``
(weights trained by backprop, no genome) is the arm's learner.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

from ..params import Interval, Options, Params, param
from . import ffnn, grnn, lrnn, mlp, multinet
from ._common import Packing

__all__ = [
    "BRAINS",
    "PACKED_BRAINS",
    "BrainParams",
    "Packing",
    "ffnn",
    "grnn",
    "lrnn",
    "multinet",
    "mlp",
]

BRAINS: dict[str, ModuleType] = {
    "ffnn": ffnn,
    "grnn": grnn,
    "lrnn": lrnn,
    "multinet": multinet,
    "mlp": mlp,
}
#: the brains that share the packed row and compiled step (the foraging world's ``[brain]``)
PACKED_BRAINS = tuple(name for name, mod in BRAINS.items() if hasattr(mod, "pack"))
BRAIN_ALIASES = (("elman", "grnn"),)  # accepted in configs, stored as the canonical name


@dataclass(frozen=True)
class BrainParams(Params):
    """The ``[brain]`` table of the packed brains."""

    name: str = param(
        "lrnn", Options(PACKED_BRAINS, aliases=BRAIN_ALIASES), "ffnn, grnn (Elman) or lrnn"
    )
    max_hidden: int = param(5, Interval(int, 1, 16), "most hidden units (paper: 5), units")
    max_memory: int = param(5, Interval(int, 1, 16), "lrnn: most memory units (paper: 5)")

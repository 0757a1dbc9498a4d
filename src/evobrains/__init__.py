"""evobrains: evolve and actively train neural controllers ("brains") for simulated robots.

``import evobrains`` stays light; ``evobrains.evaluate_genomes`` and ``evobrains.genome_bounds``
(the fitness function and box for any outside optimizer, :mod:`evobrains.interop.optimize`)
load on first use.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

_LAZY = {"evaluate_genomes", "genome_bounds"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        from .interop import optimize

        value = getattr(optimize, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'evobrains' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(list(globals()) + list(_LAZY))

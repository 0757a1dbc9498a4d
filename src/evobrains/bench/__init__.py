"""Throughput baselines: each world's compiled kernel against the plain kernel a user would
write for the same work, timed in the same run (``evobrains bench``).

``BENCHES`` maps a name to its module; each has ``run(json=False, quick=False) -> dict``.
``search`` times whole generations through the run machinery, so this package sits above
``runs`` (docs/architecture.md); :mod:`.machine` names the CPU.
"""

from __future__ import annotations

__all__ = ["BENCHES"]

BENCHES = {
    "foraging": "evobrains.bench.foraging",
    "transport": "evobrains.bench.transport",
    "search": "evobrains.bench.search",
}

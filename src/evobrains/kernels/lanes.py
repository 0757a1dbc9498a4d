"""How wide this CPU's vectors are, for kernels that pad small batches to whole vectors."""

from __future__ import annotations

__all__ = ["simd_lanes"]

_LANES: list[int] = []


def simd_lanes() -> int:
    """Doubles per vector register of this CPU (8 with AVX-512, else 4): the paper's GA asks
    for a dozen rows at a time, and a block that is not a whole number of vectors runs its
    last rows as scalar code, at several times a lane's cost."""
    if not _LANES:
        from llvmlite import binding

        feats = binding.get_host_cpu_features()
        _LANES.append(8 if feats.get("avx512f", False) else 4)
    return _LANES[0]

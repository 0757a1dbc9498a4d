"""How wide this CPU's vectors are, for kernels that pad small batches to whole vectors, and
how to cut a small batch so that every thread gets a block."""

from __future__ import annotations

__all__ = ["share_block", "simd_lanes"]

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


def share_block(rows: int, block: int) -> int:
    """``block``, or less when a batch of ``rows`` would make fewer blocks than numba has
    threads: the paper's GA asks for a dozen rows at a time, which as one block runs on one
    thread. An agent's result never depends on its block, so neither do the results."""
    from numba import get_num_threads

    return max(1, min(block, -(-rows // get_num_threads())))

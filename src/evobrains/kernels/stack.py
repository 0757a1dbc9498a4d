"""Scratch arrays on the stack of a compiled function, for LLVM's alias analysis.

The rollout's brain step writes each unit's new state into scratch rows while it reads the
weights, inputs and memory from other arrays. With every array on numba's heap, LLVM cannot
tell that the rows it stores to are not rows it loads from, so each unit's loop over agents
began with a runtime overlap check of its store against every source row (24-25 pointer
pairs for an LRNN hidden or memory unit, about 100 instructions, per unit and step: the
optimised IR of ``worlds.foraging.brain_rollout._rollout``). An ``alloca`` whose address
never leaves the function cannot alias heap memory, so with the brain's state and scratch
rows here LLVM drops those checks: the paper GA's blocks of 8-24 agents run 5-9 % faster
(docs/performance.md); large blocks are unchanged. Keep such arrays small: they live on the thread's
stack until the function returns (``brain_rollout.STACK_BYTES`` bounds them).
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array

__all__ = ["stack_zeros_2d"]


@intrinsic
def stack_zeros_2d(typingctx, rows, cols):  # noqa: ANN001, ANN201 - numba's intrinsic protocol
    """``np.zeros((rows, cols))`` (C order, float64) in the calling compiled function's stack
    frame: valid until that function returns; never return it or keep it."""
    arrty = types.Array(types.float64, 2, "C")
    sig = arrty(types.intp, types.intp)

    def codegen(context, builder, sig, args):  # noqa: ANN001, ANN202
        r, c = args
        n = builder.mul(r, c)
        itemsize = context.get_constant(types.intp, 8)
        ptr = builder.alloca(context.get_value_type(types.float64), size=n)
        cgutils.memset(builder, ptr, builder.mul(n, itemsize), 0)
        ary = make_array(arrty)(context, builder)
        populate_array(
            ary,
            data=ptr,
            shape=cgutils.pack_array(builder, [r, c]),
            strides=cgutils.pack_array(builder, [builder.mul(c, itemsize), itemsize]),
            itemsize=itemsize,
            meminfo=None,
        )
        return ary._getvalue()

    return sig, codegen

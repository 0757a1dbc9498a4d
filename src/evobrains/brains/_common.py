"""What the three Capi & Doya brains share: the packed form and the compiled step.

FFNN, GRNN (Elman) and LRNN are one network with parts switched off (Capi & Doya 2005,
sec. 2.1, eq. 1-3; all units sigmoid, no biases)::

    m_t = [sigmoid(W_im' x_t + W_mm' m_{t-1}) >= thresh]     (LRNN: binary memory units)
    h_t = sigmoid(W_ih' x_t + W_ch' h_{t-1} + W_mh' m_t)      (Elman: context = h_{t-1})
    y_t = sigmoid(W_ho' h_t)

Matrices are stored (from, to), so ``x_i = sum_j w_ji y_j`` reads ``w[j, i]`` (eq. 2).
Each brain decodes its genome into this common *packed* row: every matrix padded to the
maxima of hidden and memory units, with zeros for the connections its phenotype lacks. So
one compiled kernel serves every brain, and a padded zero adds an exact 0.0 to a sum, which
keeps the padded kernel bit-identical to a reference that loops over the used units only.
The packed row also holds each memory threshold as a bound on the net input
(:func:`threshold_input`), so the kernels decide a memory unit without its sigmoid, with the
same result on every input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numba import njit

from ..genome import StructureKey
from ..kernels import fastmath as fm

__all__ = [
    "Packing",
    "block_step",
    "fixed_step",
    "sizes_tag",
    "tag_size",
    "threshold_input",
    "unit_mask",
    "WEIGHT_RANGE",
]

WEIGHT_RANGE = 10.0  # sec. 2.2: input weights in [-10, 10], self [0, 10], lateral [-10, 0]

# The packed row: (name, shape) in order; sizes use n_in, n_out, H (max hidden), M (max memory).
# ``thresh_input`` is derived at packing, never given: see :func:`threshold_input`.
_PACKED = ("w_ih", "w_ch", "w_mh", "w_ho", "w_im", "w_mm", "thresh", "h0", "m0", "thresh_input")


@njit(cache=True, error_model="numpy")
def _ordered(x: float) -> np.int64:
    """An int64 key in the order of the doubles (-0.0 and +0.0 share key 0)."""
    b = fm.f64_as_i64(x)
    return b if b >= 0 else -(b & np.int64(0x7FFFFFFFFFFFFFFF))


@njit(cache=True, error_model="numpy")
def _from_ordered(k: np.int64) -> float:
    return fm.i64_as_f64(k) if k >= 0 else fm.i64_as_f64((-k) | np.int64(-0x8000000000000000))


@njit(cache=True, error_model="numpy")
def _threshold_inputs(t: np.ndarray, out: np.ndarray) -> None:
    k_min, k_max = _ordered(-800.0), _ordered(800.0)
    for i in range(t.size):
        ti = t.flat[i]
        if fm.sigmoid(-800.0) >= ti:  # fires at any input (fm.exp clamps at -708)
            out.flat[i] = -np.inf
            continue
        if fm.sigmoid(800.0) < ti:  # never fires (an absent unit: 2.0)
            out.flat[i] = np.inf
            continue
        # bracket sigmoid(lo) < t <= sigmoid(hi) around the logit, in the doubles' order,
        # widening by doubling steps (a few ulps off except where the sigmoid saturates);
        # the steps stop at 2**61, so no key sum overflows
        guess = -np.log(1.0 / ti - 1.0) if ti < 1.0 else 800.0
        k = _ordered(min(max(guess, -800.0), 800.0))
        step = np.int64(1)
        if fm.sigmoid(_from_ordered(k)) >= ti:
            hi = k
            while True:
                if hi <= k_min + step:
                    lo = k_min
                    break
                lo = hi - step
                if fm.sigmoid(_from_ordered(lo)) < ti:
                    break
                hi = lo
                step = min(step * 2, np.int64(1) << 61)
        else:
            lo = k
            while True:
                if lo >= k_max - step:
                    hi = k_max
                    break
                hi = lo + step
                if fm.sigmoid(_from_ordered(hi)) >= ti:
                    break
                lo = hi
                step = min(step * 2, np.int64(1) << 61)
        while hi > lo + 1:  # bisect to adjacent doubles
            mid = (lo >> 1) + (hi >> 1) + (lo & hi & 1)  # no overflow: keys span 2**63
            if fm.sigmoid(_from_ordered(mid)) >= ti:
                hi = mid
            else:
                lo = mid
        out.flat[i] = _from_ordered(hi)


def threshold_input(thresh: np.ndarray) -> np.ndarray:
    """The smallest net input ``a`` (a double) with ``fm.sigmoid(a) >= thresh``, elementwise
    (-inf: any input fires; +inf: none does).

    A binary memory unit fires when the sigmoid of its net input reaches its threshold
    (eq. 3). ``fm.sigmoid`` is non-decreasing (tested), so that is ``net >= threshold_input``
    exactly: the kernel compares the sum with this bound and skips the unit's exp and
    division, 5 of an LRNN's 12 sigmoids a step. Found at packing by bracketing the logit
    of ``thresh`` in the order of the doubles and bisecting to adjacent ones, about 6
    sigmoids per unit (the bound is unique, so the bracket only changes the work)."""
    t = np.ascontiguousarray(thresh, dtype=np.float64)
    out = np.empty_like(t)
    _threshold_inputs(t, out)
    return out


@dataclass(frozen=True)
class Packing:
    """Offsets of the padded matrices in a packed row of ``size`` float64."""

    n_in: int
    n_out: int
    H: int
    M: int

    def shapes(self) -> dict[str, tuple[int, ...]]:
        i, o, H, M = self.n_in, self.n_out, self.H, self.M
        return {
            "w_ih": (i, H), "w_ch": (H, H), "w_mh": (M, H), "w_ho": (H, o),
            "w_im": (i, M), "w_mm": (M, M), "thresh": (M,), "h0": (H,), "m0": (M,),
            "thresh_input": (M,),
        }  # fmt: skip

    @cached_property
    def offsets(self) -> np.ndarray:
        """int64 start of each block, in the order of ``_PACKED``, then the total size
        (computed once: every pack and rollout reads it)."""
        sizes = [math.prod(s) for s in self.shapes().values()]
        return np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)

    @property
    def size(self) -> int:
        return int(self.offsets[-1])

    def pack(self, parts: dict[str, np.ndarray], n: int) -> np.ndarray:
        """(n, size) rows from (n, *shape) blocks; missing blocks are zeros, except
        ``thresh``, whose default 2.0 keeps an absent memory unit always off; and
        ``thresh_input``, which is always :func:`threshold_input` of ``thresh``."""
        if "thresh_input" in parts:
            raise ValueError("thresh_input: derived from thresh, not given")
        out = np.zeros((n, self.size))
        off = self.offsets
        for k, name in enumerate(self.shapes()):
            if name in parts:
                out[:, off[k] : off[k + 1]] = np.asarray(parts[name]).reshape(
                    n, off[k + 1] - off[k])  # fmt: skip
            elif name == "thresh":
                out[:, off[k] : off[k + 1]] = 2.0
        t, b = _PACKED.index("thresh"), _PACKED.index("thresh_input")
        out[:, off[b] : off[b + 1]] = threshold_input(out[:, off[t] : off[t + 1]])
        return out

    def unpack(self, row: np.ndarray) -> dict[str, np.ndarray]:
        off = self.offsets
        return {
            name: row[off[k] : off[k + 1]].reshape(shape)
            for k, (name, shape) in enumerate(self.shapes().items())
        }


def unit_mask(count: np.ndarray, maximum: int) -> np.ndarray:
    """(N, maximum) bool: unit k is used when k < count."""
    return np.arange(maximum)[None, :] < np.asarray(count).reshape(-1, 1)


# all a feed-forward or Elman active mask depends on: the hidden-unit count
hidden_count_key = StructureKey(("n_hidden",))


def hidden_units(lay: Any, g: np.ndarray) -> np.ndarray:
    """(N, H) bool: the hidden units each genome uses (its ceil-decoded ``n_hidden``)."""
    return unit_mask(lay.decode_int(g, "n_hidden")[:, 0], lay.segment("n_hidden").int_range[1])


def feedforward_masks(lay: Any, hid: np.ndarray) -> list[np.ndarray]:
    """Functional-gene masks of the ``w_ih`` (in -> hidden) and ``w_ho`` (hidden -> out)
    segments, flattened per row: a weight counts when its hidden unit is used."""
    n = hid.shape[0]
    n_in, n_out = lay.segment("w_ih").shape[0], lay.segment("w_ho").shape[1]
    return [np.repeat(hid[:, None, :], n_in, axis=1).reshape(n, -1),
            np.repeat(hid[:, :, None], n_out, axis=2).reshape(n, -1)]  # fmt: skip


def feedforward_decode(lay: Any, g: np.ndarray, nh: int) -> dict[str, np.ndarray]:
    """The used part of ``w_ih`` and ``w_ho`` of one genome row ``g`` (1, G), (from, to)."""
    return {"w_ih": lay.get(g, "w_ih")[0][:, :nh].copy(),
            "w_ho": lay.get(g, "w_ho")[0][:nh, :].copy()}  # fmt: skip


# -- the compiled step, vectorised across a block of agents ------------------------------
# W is (P, B): packed rows transposed, so each weight is a contiguous vector over agents.


@njit(cache=True, error_model="numpy")
def _matvec_add(W: np.ndarray, start: int, n_from: int, n_to: int, k: int,
                src: np.ndarray, acc: np.ndarray) -> None:  # fmt: skip
    """acc += sum_j W[start + j * n_to + k] * src[j] (j in order, for every agent)."""
    B = acc.shape[0]
    for j in range(n_from):
        w = W[start + j * n_to + k]
        s = src[j]
        for a in range(B):
            acc[a] += w[a] * s[a]


@njit(cache=True, error_model="numpy")
def block_step(
    W: np.ndarray,
    off: np.ndarray,
    dims: tuple[int, int, int, int],
    use_ctx: bool,
    use_mem: bool,
    x: np.ndarray,
    h: np.ndarray,
    m: np.ndarray,
    y: np.ndarray,
    work: np.ndarray,
) -> None:
    """One network step for B agents: reads inputs ``x`` (n_in, B), updates the hidden
    state ``h`` (H, B) (it is also the Elman context) and memory ``m`` (M, B) in place, and
    writes outputs ``y`` (n_out, B). ``work`` is (H + M + 1, B) scratch."""
    n_in, n_out, H, M = dims
    B = x.shape[1]
    acc = work[H + M]
    if use_mem:  # memory first: the hidden layer reads this step's memory (fidelity.md)
        for i in range(M):
            for a in range(B):
                acc[a] = 0.0
            _matvec_add(W, off[4], n_in, M, i, x, acc)
            _matvec_add(W, off[5], M, M, i, m, acc)
            bound = W[off[9] + i]  # sigmoid(acc) >= thresh, as acc >= threshold_input
            new = work[H + i]
            for a in range(B):
                new[a] = 1.0 if acc[a] >= bound[a] else 0.0
        for i in range(M):
            m[i, :] = work[H + i]
    for k in range(H):
        for a in range(B):
            acc[a] = 0.0
        _matvec_add(W, off[0], n_in, H, k, x, acc)
        if use_ctx:
            _matvec_add(W, off[1], H, H, k, h, acc)
        if use_mem:
            _matvec_add(W, off[2], M, H, k, m, acc)
        new = work[k]
        for a in range(B):
            new[a] = fm.sigmoid(acc[a])
    for k in range(H):
        h[k, :] = work[k]
    for o in range(n_out):
        for a in range(B):
            acc[a] = 0.0
        _matvec_add(W, off[3], H, n_out, o, h, acc)
        out = y[o]
        for a in range(B):
            out[a] = fm.sigmoid(acc[a])


# -- the same step with the sizes known to the compiler ----------------------------------
def sizes_tag(dims: tuple[int, int, int, int], use_ctx: bool, use_mem: bool) -> tuple:
    """The sizes as a value whose numba *type* holds them: one empty array per size, with
    size + 1 dimensions (n_in, n_out, H, M, then 1 or 0 for ``use_ctx`` and ``use_mem``;
    arrays of at least one dimension because a ``prange`` body takes neither nested tuples
    nor 0-d arrays). A kernel that takes it compiles once per shape, with every loop bound
    a constant (:func:`fixed_step`, :func:`tag_size`)."""
    return tuple(np.empty((0,) * (int(d) + 1)) for d in (*dims, bool(use_ctx), bool(use_mem)))


@njit(cache=True, inline="always")
def tag_size(tag: np.ndarray) -> int:
    """One size of :func:`sizes_tag`, a compile-time constant."""
    return tag.ndim - 1


@njit(cache=True, inline="always", error_model="numpy")
def fixed_step(W: np.ndarray, off: np.ndarray, sizes: tuple, x: np.ndarray, h: np.ndarray,
               m: np.ndarray, y: np.ndarray, work: np.ndarray) -> None:  # fmt: skip
    """:func:`block_step` with the sizes from ``sizes`` (:func:`sizes_tag`), bit for bit.

    Each unit is one loop over agents that sums all its sources in the same order as
    :func:`block_step` (inputs, context, memory; j ascending), with the sum in a register:
    the source loops have constant bounds, so LLVM unrolls them and vectorises over agents.
    """
    n_in, n_out = tag_size(sizes[0]), tag_size(sizes[1])
    H, M = tag_size(sizes[2]), tag_size(sizes[3])
    use_ctx, use_mem = tag_size(sizes[4]) == 1, tag_size(sizes[5]) == 1
    B = x.shape[1]
    if use_mem:  # memory first: the hidden layer reads this step's memory (fidelity.md)
        for i in range(M):
            rx, rm, rb = off[4] + i, off[5] + i, off[9] + i
            for a in range(B):
                acc = 0.0
                for j in range(n_in):
                    acc += W[rx + j * M, a] * x[j, a]
                for j in range(M):
                    acc += W[rm + j * M, a] * m[j, a]
                work[H + i, a] = 1.0 if acc >= W[rb, a] else 0.0  # threshold_input
        for i in range(M):  # element loops: a slice copy costs more than its work at small B
            for a in range(B):
                m[i, a] = work[H + i, a]
    for k in range(H):
        rx, rc, rm = off[0] + k, off[1] + k, off[2] + k
        for a in range(B):
            acc = 0.0
            for j in range(n_in):
                acc += W[rx + j * H, a] * x[j, a]
            if use_ctx:
                for j in range(H):
                    acc += W[rc + j * H, a] * h[j, a]
            if use_mem:
                for j in range(M):
                    acc += W[rm + j * H, a] * m[j, a]
            work[k, a] = fm.sigmoid(acc)
    for k in range(H):
        for a in range(B):
            h[k, a] = work[k, a]
    for o in range(n_out):
        ro = off[3] + o
        for a in range(B):
            acc = 0.0
            for j in range(H):
                acc += W[ro + j * n_out, a] * h[j, a]
            y[o, a] = fm.sigmoid(acc)

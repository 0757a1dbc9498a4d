"""Evolved foraging brains as policies for the Gymnasium environments.

:class:`BrainPolicy` runs the compiled brain step the rollout runs
(:func:`evobrains.brains._common.block_step`) on observations from outside, so a genome
stepped through ``ForagingEnv`` earns what ``ForagingProblem.evaluate`` gives it for the same
episode seed, bit for bit. It needs only the core install.
"""

from __future__ import annotations

import numpy as np

from ..brains._common import block_step
from ..genome import check_genomes
from ..worlds.foraging import ForagingProblem

__all__ = ["BrainPolicy"]


class BrainPolicy:
    """n genomes' brains as a batched policy: ``policy(obs (n, n_in)) -> actions (n, 2)``.

    The recurrent state (Elman context, LRNN memory) lives in the policy: call
    :meth:`reset` when an episode starts (``mask`` selects rows; vector envs with next-step
    autoreset reset a row when its episode has ended).

    >>> problem = ForagingProblem(ForagingParams(), BrainParams(name="lrnn"), run_seed)
    >>> policy = BrainPolicy(problem, genome)
    >>> obs, _ = env.reset(seed=s); policy.reset()
    >>> obs, reward, terminated, truncated, info = env.step(policy(obs)[0])
    """

    def __init__(self, problem: ForagingProblem, genomes: np.ndarray) -> None:
        g = check_genomes(genomes, problem.layout)
        pk = problem.packing
        self.n = g.shape[0]
        self._W = np.ascontiguousarray(problem.brain.pack(g, problem.layout, pk).T)
        self._off = pk.offsets
        self._dims = (pk.n_in, pk.n_out, pk.H, pk.M)
        self._ctx, self._mem = problem.brain.USES_CONTEXT, problem.brain.USES_MEMORY
        self._h = np.zeros((pk.H, self.n))
        self._m = np.zeros((pk.M, self.n))
        self._y = np.zeros((pk.n_out, self.n))
        self._work = np.zeros((pk.H + pk.M + 1, self.n))
        self.reset()

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Initial hidden and memory state (the genome's ``h0``, ``m0``) for rows ``mask``."""
        rows = slice(None) if mask is None else np.asarray(mask, dtype=bool)
        H, M, off = self._dims[2], self._dims[3], self._off
        self._h[:, rows] = self._W[off[7] : off[7] + H][:, rows]
        self._m[:, rows] = self._W[off[8] : off[8] + M][:, rows]

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Wheel outputs (n, 2) in [0, 1] for observations (n, n_in) (or (n_in,) when n = 1)."""
        x = np.ascontiguousarray(np.asarray(obs, dtype=np.float64).reshape(self.n, -1).T)
        if x.shape[0] != self._dims[0]:
            raise ValueError(f"obs: got {np.shape(obs)}; allowed: ({self.n}, {self._dims[0]})")
        block_step(
            self._W,
            self._off,
            self._dims,
            self._ctx,
            self._mem,
            x,
            self._h,
            self._m,
            self._y,
            self._work,
        )
        return self._y.T.copy()

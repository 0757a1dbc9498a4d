"""Multinet brain of Zhang et al. (sec. 3, Fig. 7): chaotic RNN -> SOM -> Cognitron.

Layers, bottom up:

1. **Input layer**: the robot's detector values ``I`` (24 for the transport world).
2. **Chaotic recurrent layer** (eq. 2): 84 Aihara chaotic neurons on a virtual cylinder of
   ``rings x per_ring`` sites; a connection j -> i exists with a probability that falls with
   their distance on the cylinder, and is excitatory or inhibitory by the type of j (Dale's
   rule). With ke = kf = kr = k and g(x) = x, eq. 2 is computed with decaying traces::

       xi_i   <- k xi_i   + sum_j v_ij I_j          (external inputs)
       eta_i  <- k eta_i  + sum_j w_ij x_j          (feedback)
       zeta_i <- k zeta_i - alpha x_i               (refractoriness)
       x_i    <- f(xi_i + eta_i + zeta_i - theta),  f(y) = 1 / (1 + exp(-y / eps))

   The weights learn by the modified Hebbian rule of eq. 3, once per input, on their
   magnitudes (the sign is the presynaptic neuron's type)::

       |w_ij| <- |w_ij| + gamma (1 - |w_ij|) x_i x_j - kappa |w_ij|

3. **SOM** (5 x 5, Gaussian neighbourhood): at every RNN update the unit nearest to x wins
   and its neighbourhood moves toward x. The RNN iterates for one input until the winner has
   stayed the same ``settle_iterations`` times or ``max_iterations`` is reached; the ultimate
   winner is then the unit nearest to any of the last patterns (sec. 3).
4. **Cognitron output layer** (9 units: 8 moves + stay): the move is the argmax of the
   ultimate winner's weights ``u[c, :]``; after the move the reinforcement ``s`` in [-1, 1]
   updates the chosen weight (our reading of the lost eq. 5-6)::

       u_ca <- u_ca + eta a_c s (1 - u_ca)   if s >= 0
       u_ca <- u_ca + eta a_c s u_ca         otherwise,   a_c = 1 / (1 + |x - m_c|)

The genome carries the scalars of these rules and, optionally, the initial Cognitron
weights (:func:`multinet_layout`); the topology and the initial weight patterns are fixed by
``topology_seed``, the same for every individual. Learning happens during a robot's life
(each clone on its own copy); evolution acts only on the genome.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from ..genome import GenomeLayout, Segment
from ..params import Boolean, Interval, Params, param

__all__ = [
    "MultinetParams",
    "Topology",
    "SCALARS",
    "multinet_layout",
    "build_topology",
    "decode_genomes",
    "think",
    "rnn_update",
    "som_winner",
    "som_update",
    "hebbian_update",
    "cognitron_update",
    "neuron_map_lyapunov",
    "network_lyapunov",
]

# (name, low, high, help): the scalar genes, in genome order. Ranges hold Aihara's chaotic
# regime (k = 0.7, alpha = 1, eps = 0.02) well inside.
SCALARS: tuple[tuple[str, float, float, str], ...] = (
    ("k", 0.2, 0.95, "decay of the traces, ke = kf = kr (eq. 2)"),
    ("alpha", 0.2, 2.0, "refractoriness scale (eq. 2)"),
    ("theta", -3.0, 3.0, "threshold of every chaotic neuron (eq. 2)"),
    ("eps", 0.01, 0.1, "steepness: f(y) = 1/(1+exp(-y/eps))"),
    ("w_exc", 0.0, 1.0, "scale of the initial excitatory weight magnitudes"),
    ("w_inh", 0.0, 1.0, "scale of the initial inhibitory weight magnitudes"),
    ("v_scale", 0.0, 2.0, "scale of the input weights v_ij"),
    ("hebb_rate", 0.0, 0.2, "gamma of the Hebbian rule (eq. 3)"),
    ("hebb_decay", 0.0, 0.05, "kappa of the weight decay K(w) = kappa w (eq. 3)"),
    ("som_rate", 0.0, 0.5, "SOM learning rate per RNN update"),
    ("out_rate", 0.0, 1.0, "Cognitron reinforcement rate eta (eq. 5-6)"),
)
S_K, S_ALPHA, S_THETA, S_EPS, S_WEXC, S_WINH, S_V, S_HEBB, S_DECAY, S_SOM, S_OUT = range(11)
N_OUTPUTS = 9  # 8 directions + stay (sec. 4)


@dataclass(frozen=True)
class MultinetParams(Params):
    rings: int = param(7, Interval(int, 1, 64), "rings of the virtual cylinder")
    per_ring: int = param(12, Interval(int, 2, 256), "neurons per ring (7 x 12 = 84, sec. 3)")
    inhibitory_fraction: float = param(
        0.2, Interval(float, 0, 1), "share of inhibitory neurons (their outgoing weights < 0)"
    )
    connect_prob: float = param(
        0.6, Interval(float, 0, 1), "probability of a connection between cylinder neighbours"
    )
    connect_length: float = param(
        1.5,
        Interval(float, 0, None, closed="neither"),
        "decay length of the connection probability, in cylinder sites",
    )
    input_prob: float = param(0.5, Interval(float, 0, 1), "probability of an input -> neuron link")
    som_rows: int = param(5, Interval(int, 1, 32), "SOM grid rows")
    som_cols: int = param(5, Interval(int, 1, 32), "SOM grid columns")
    som_sigma: float = param(
        1.0, Interval(float, 0, 1e6, closed="right"), "SOM neighbourhood width, in grid units"
    )
    max_iterations: int = param(
        30, Interval(int, 1, 10_000), "cap on RNN iterations per input (an oscillation)"
    )
    settle_iterations: int = param(
        4, Interval(int, 1, 10_000), "the winner is settled after this many equal iterations"
    )
    topology_seed: int = param(
        0, Interval(int, 0, 2**63 - 1), "seed of the fixed topology and initial weight patterns"
    )
    evolve_output_weights: bool = param(
        True, Boolean(), "the genome carries the initial Cognitron weights (else all 0.5)"
    )

    def _check_fields(self) -> None:
        if self.settle_iterations > self.max_iterations:
            self._fail(
                "settle_iterations",
                self.settle_iterations,
                f"an integer <= max_iterations ({self.max_iterations})",
            )

    @property
    def n_neurons(self) -> int:
        return self.rings * self.per_ring

    @property
    def n_som(self) -> int:
        return self.som_rows * self.som_cols


def multinet_layout(params: MultinetParams) -> GenomeLayout:
    """The genome: the scalar genes of ``SCALARS``, then (optionally) ``u0`` (n_som, 9)."""
    segs = [Segment(name, (1,), lo, hi, help=h) for name, lo, hi, h in SCALARS]
    if params.evolve_output_weights:
        segs.append(
            Segment("u0", (params.n_som, N_OUTPUTS), 0.0, 1.0, help="initial Cognitron weights")
        )
    return GenomeLayout(tuple(segs), name="multinet")


@dataclass(frozen=True)
class Topology:
    """Fixed structure shared by every individual (from ``topology_seed``).

    The recurrent weights are a CSR matrix by postsynaptic neuron: ``rowptr`` (n+1,),
    ``col`` (E,) presynaptic index, ``sign`` (E,) +1/-1, ``mag`` (E,) in [0, 1] (scaled by the
    genome's w_exc/w_inh). ``v`` (n, n_in) input weights in [-1, 1] (scaled by v_scale),
    ``som0`` (n_som, n) initial SOM weights, ``hmat`` (n_som, n_som) neighbourhood factors.
    """

    rowptr: np.ndarray
    col: np.ndarray
    sign: np.ndarray
    mag: np.ndarray
    v: np.ndarray
    som0: np.ndarray
    hmat: np.ndarray
    inhibitory: np.ndarray


def cylinder_distance(a: int, b: int, per_ring: int) -> int:
    """Manhattan distance on the cylinder: ring difference + wrapped position difference."""
    ra, ca = divmod(a, per_ring)
    rb, cb = divmod(b, per_ring)
    dc = abs(ca - cb)
    return abs(ra - rb) + min(dc, per_ring - dc)


def build_topology(params: MultinetParams, n_inputs: int) -> Topology:
    """Draw the cylinder's connections and the initial weight patterns."""
    rng = np.random.default_rng(np.random.SeedSequence([params.topology_seed, 0x4D4E4554]))
    n, pr = params.n_neurons, params.per_ring
    inhibitory = rng.random(n) < params.inhibitory_fraction
    rowptr, col = [0], []
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            d = cylinder_distance(i, j, pr)
            p = params.connect_prob * np.exp(-(d - 1) / params.connect_length)
            if rng.random() < p:
                col.append(j)
        rowptr.append(len(col))
    col_a = np.asarray(col, dtype=np.int64)
    sign = np.where(inhibitory[col_a], -1.0, 1.0)
    mag = rng.random(col_a.size)
    v = (rng.random((n, n_inputs)) * 2.0 - 1.0) * (rng.random((n, n_inputs)) < params.input_prob)
    som0 = rng.random((params.n_som, n))
    gr, gc = np.divmod(np.arange(params.n_som), params.som_cols)
    d2 = (gr[:, None] - gr[None, :]) ** 2 + (gc[:, None] - gc[None, :]) ** 2
    hmat = np.exp(-d2 / (2.0 * params.som_sigma**2))
    hmat[hmat < 1e-3] = 0.0  # far units do not move: skipped in the update (why: speed)
    return Topology(
        np.asarray(rowptr, dtype=np.int64),
        col_a,
        sign.astype(np.float64),
        mag,
        np.ascontiguousarray(v),
        som0,
        hmat,
        inhibitory,
    )


def decode_genomes(
    genomes: np.ndarray, params: MultinetParams, layout: GenomeLayout
) -> tuple[np.ndarray, np.ndarray]:
    """(N, 11) scalar genes and (N, n_som, 9) initial Cognitron weights."""
    g = np.atleast_2d(np.asarray(genomes, dtype=np.float64))
    scal = np.ascontiguousarray(np.concatenate([layout.get(g, s[0]) for s in SCALARS], axis=1))
    if params.evolve_output_weights:
        u0 = np.ascontiguousarray(layout.get(g, "u0"))
    else:
        u0 = np.full((g.shape[0], params.n_som, N_OUTPUTS), 0.5)
    return scal, u0


# -- compiled pieces ---------------------------------------------------------------------


@nb.njit(cache=True)
def rnn_update(
    vi: np.ndarray,
    rowptr: np.ndarray,
    col: np.ndarray,
    w: np.ndarray,
    xi: np.ndarray,
    eta: np.ndarray,
    zeta: np.ndarray,
    x: np.ndarray,
    xnew: np.ndarray,
    k: float,
    alpha: float,
    theta: float,
    eps: float,
) -> None:
    """One iteration of eq. 2 (traces), in place; ``vi`` = V I for the held input."""
    n = x.shape[0]
    for i in range(n):
        s = 0.0
        for e in range(rowptr[i], rowptr[i + 1]):
            s += w[e] * x[col[e]]
        xi[i] = k * xi[i] + vi[i]
        eta[i] = k * eta[i] + s
        zeta[i] = k * zeta[i] - alpha * x[i]
        y = xi[i] + eta[i] + zeta[i] - theta
        xnew[i] = 1.0 / (1.0 + np.exp(-y / eps))
    for i in range(n):
        x[i] = xnew[i]


@nb.njit(cache=True)
def som_winner(som: np.ndarray, x: np.ndarray) -> tuple:
    """(index, squared distance) of the unit nearest to x; ties go to the lower index."""
    best, bd = 0, np.inf
    for u in range(som.shape[0]):
        d = 0.0
        for i in range(x.shape[0]):
            t = x[i] - som[u, i]
            d += t * t
        if d < bd:
            best, bd = u, d
    return best, bd


@nb.njit(cache=True)
def som_update(som: np.ndarray, x: np.ndarray, c: int, hmat: np.ndarray, rate: float) -> None:
    """m_u <- m_u + rate h(c, u) (x - m_u) for every unit with h > 0."""
    for u in range(som.shape[0]):
        h = hmat[c, u]
        if h == 0.0:
            continue
        a = rate * h
        for i in range(x.shape[0]):
            som[u, i] += a * (x[i] - som[u, i])


@nb.njit(cache=True)
def hebbian_update(
    rowptr: np.ndarray,
    col: np.ndarray,
    sign: np.ndarray,
    mag: np.ndarray,
    w: np.ndarray,
    x: np.ndarray,
    gamma: float,
    kappa: float,
) -> None:
    """Eq. 3 on the magnitudes: m <- m + gamma (1 - m) x_i x_j - kappa m; w = sign m."""
    for i in range(rowptr.shape[0] - 1):
        xi = x[i]
        for e in range(rowptr[i], rowptr[i + 1]):
            m = mag[e]
            m = m + gamma * (1.0 - m) * (xi * x[col[e]]) - kappa * m
            mag[e] = m
            w[e] = sign[e] * m


@nb.njit(cache=True)
def cognitron_update(u: np.ndarray, c: int, a: int, act: float, s: float, rate: float) -> None:
    """Reinforce (s >= 0) or weaken (s < 0) the chosen move a of winner c; u stays in [0, 1]."""
    if s >= 0.0:
        u[c, a] += rate * act * s * (1.0 - u[c, a])
    else:
        u[c, a] += rate * act * s * u[c, a]


@nb.njit(cache=True)
def think(
    inp: np.ndarray,
    v: np.ndarray,
    rowptr: np.ndarray,
    col: np.ndarray,
    sign: np.ndarray,
    mag: np.ndarray,
    w: np.ndarray,
    xi: np.ndarray,
    eta: np.ndarray,
    zeta: np.ndarray,
    x: np.ndarray,
    xnew: np.ndarray,
    vi: np.ndarray,
    som: np.ndarray,
    hmat: np.ndarray,
    scal: np.ndarray,
    max_iter: int,
    settle: int,
    hist_w: np.ndarray,
    hist_d: np.ndarray,
    rec_w: np.ndarray,
    learn: bool,
) -> tuple:
    """Iterate the RNN on one input until the SOM winner settles or ``max_iter``.

    Returns (ultimate winner, its activation a_c, iterations, settled). ``rec_w`` (>=
    max_iter,) receives the winner of every iteration (-1 after the last) when its length
    is > 0. ``hist_w``/``hist_d`` are scratch of length ``settle``.
    """
    n = x.shape[0]
    k, alpha, theta, eps = scal[S_K], scal[S_ALPHA], scal[S_THETA], scal[S_EPS]
    for i in range(n):
        s = 0.0
        for j in range(inp.shape[0]):
            s += v[i, j] * inp[j]
        vi[i] = s * scal[S_V]
    prev, same, it, settled = -1, 0, 0, False
    while it < max_iter:
        rnn_update(vi, rowptr, col, w, xi, eta, zeta, x, xnew, k, alpha, theta, eps)
        c, d2 = som_winner(som, x)
        if learn:
            som_update(som, x, c, hmat, scal[S_SOM])
        hist_w[it % settle] = c
        hist_d[it % settle] = d2
        if rec_w.shape[0] > 0:
            rec_w[it] = c
        it += 1
        same = same + 1 if c == prev else 1
        prev = c
        if same >= settle:
            settled = True
            break
    if rec_w.shape[0] > 0:
        for t in range(it, rec_w.shape[0]):
            rec_w[t] = -1
    # the ultimate winner: nearest unit to one of the last patterns (all equal if settled)
    m = min(it, settle)
    best, bd = hist_w[0], hist_d[0]
    for t in range(1, m):
        if hist_d[t] < bd:
            best, bd = hist_w[t], hist_d[t]
    if learn:
        hebbian_update(rowptr, col, sign, mag, w, x, scal[S_HEBB], scal[S_DECAY])
    return best, 1.0 / (1.0 + np.sqrt(bd)), it, settled


# -- Lyapunov exponents ------------------------------------------------------------------


@nb.njit(cache=True)
def neuron_map_lyapunov(k: float, alpha: float, eps: float, a: float, n: int, skip: int) -> float:
    """Largest Lyapunov exponent of Aihara's single neuron y <- k y - alpha f(y) + a.

    lambda = mean log |k - alpha f'(y)|, f' = f (1 - f) / eps, after ``skip`` transients.
    Our neuron with no inputs is this map with a = -theta (1 - k) (y shifted by theta).
    """
    y, acc = 0.1, 0.0
    for t in range(skip + n):
        f = 1.0 / (1.0 + np.exp(-y / eps))
        if t >= skip:
            acc += np.log(abs(k - alpha * f * (1.0 - f) / eps) + 1e-300)
        y = k * y - alpha * f + a
    return acc / n


@nb.njit(cache=True)
def network_lyapunov(
    inp: np.ndarray,
    v: np.ndarray,
    rowptr: np.ndarray,
    col: np.ndarray,
    w: np.ndarray,
    scal: np.ndarray,
    n_steps: int,
    skip: int,
    d0: float,
) -> float:
    """Largest Lyapunov exponent (per iteration) of the recurrent layer, weights frozen,
    driven by the constant input ``inp``: two trajectories of the full trace state
    (xi, eta, zeta, x), the copy renormalised to distance ``d0`` after every step
    (Benettin et al. 1980)."""
    n = v.shape[0]
    k, alpha, theta, eps = scal[S_K], scal[S_ALPHA], scal[S_THETA], scal[S_EPS]
    vi = np.zeros(n)
    for i in range(n):
        s = 0.0
        for j in range(inp.shape[0]):
            s += v[i, j] * inp[j]
        vi[i] = s * scal[S_V]
    st = np.zeros((2, 4, n))  # trajectory, (xi, eta, zeta, x), neuron
    st[0, 3, :] = 0.5
    tmp = np.empty(n)
    for _ in range(skip):
        rnn_update(
            vi, rowptr, col, w, st[0, 0], st[0, 1], st[0, 2], st[0, 3], tmp, k, alpha, theta, eps
        )
    st[1] = st[0]
    st[1, 1, 0] += d0  # perturb one feedback trace
    acc = 0.0
    for _ in range(n_steps):
        for r in range(2):
            rnn_update(
                vi,
                rowptr,
                col,
                w,
                st[r, 0],
                st[r, 1],
                st[r, 2],
                st[r, 3],
                tmp,
                k,
                alpha,
                theta,
                eps,
            )
        d = 0.0
        for q in range(4):
            for i in range(n):
                t = st[1, q, i] - st[0, q, i]
                d += t * t
        d = np.sqrt(d)
        if d == 0.0:  # both collapsed onto the same fixed point: strongly contracting
            acc += np.log(1e-300 / d0)
            st[1] = st[0]
            st[1, 1, 0] += d0
            continue
        acc += np.log(d / d0)
        for q in range(4):
            for i in range(n):
                st[1, q, i] = st[0, q, i] + (st[1, q, i] - st[0, q, i]) * (d0 / d)
    return acc / n_steps

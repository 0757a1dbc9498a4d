"""A sigmoid multilayer perceptron trained by backpropagation with momentum.

The network of Zhang et al.'s robot arm (sec. 2): 30 binary inputs, one hidden layer (20 units
by default), 24 sigmoid outputs, trained by "a connectionist learning method, such as
backpropagation" (Rumelhart, Hinton & Williams 1986) on the squared error, with momentum.

Small pure pieces, optax-like: :func:`init_weights`, :func:`forward`, :func:`loss_and_grads`,
:func:`momentum_step`, :func:`train_epochs`. :class:`MLP` holds weights *and* the momentum
buffer, so that training continues where it stopped when the training set grows (no restart).
Batch first: ``X`` is ``(N, n_in)``, outputs ``(N, n_out)``. Full-batch epochs make the result
independent of example order, hence deterministic given the initial ``Generator``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from ..params import Interval, Options, Params, param

__all__ = [
    "MLPParams",
    "MLPWeights",
    "FitResult",
    "MLP",
    "init_weights",
    "forward",
    "predict",
    "loss_and_grads",
    "momentum_step",
    "train_epochs",
    "train_online",
]


@dataclass(frozen=True)
class MLPParams(Params):
    hidden: int = param(20, Interval(int, 1, 10_000), "hidden sigmoid units")
    learning_rate: float = param(
        2.0, Interval(float, 0, None, closed="neither"), "step size on the mean-example gradient"
    )
    momentum: float = param(0.9, Interval(float, 0, 1, closed="left"), "momentum coefficient")
    init_scale: float = param(
        0.5, Interval(float, 0, None), "std of the initial weights x sqrt(fan_in)"
    )
    flat_spot: float = param(
        0.0,
        Interval(float, 0, 1),
        "added to the output sigmoid's derivative (Fahlman 1988); 0 = plain backprop",
    )
    init: str = param(
        "uniform", Options(("uniform", "normal")), "distribution of the initial weights"
    )
    update: str = param(
        "batch",
        Options(("batch", "online")),
        "'batch' = one step per epoch on the mean gradient; 'online' = one step per example "
        "(classic backprop), examples in a fresh random order every epoch",
    )


class MLPWeights(NamedTuple):
    """One hidden layer: ``w1 (n_in, H)``, ``b1 (H,)``, ``w2 (H, n_out)``, ``b2 (n_out,)``."""

    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: np.ndarray

    def map(self, fn, *others: MLPWeights) -> MLPWeights:  # noqa: ANN001
        return MLPWeights(*(fn(*parts) for parts in zip(self, *others)))

    def copy(self) -> MLPWeights:
        return MLPWeights(*(a.copy() for a in self))


class FitResult(NamedTuple):
    epochs: int  # epochs run in this call
    accepted: bool  # whether the acceptance test passed
    loss: float  # mean squared error (0.5 * sum over outputs) at the last epoch's forward pass
    max_error: float  # largest |output - target| on the training set at that pass


def _sigmoid(a: np.ndarray) -> np.ndarray:
    # Clipping keeps exp finite; the gradient there is ~1e-22 anyway.
    return 1.0 / (1.0 + np.exp(-np.clip(a, -60.0, 60.0)))


def init_weights(
    rng: np.random.Generator,
    n_in: int,
    n_hidden: int,
    n_out: int,
    *,
    scale: float = 0.5,
    dist: str = "uniform",
) -> MLPWeights:
    """Small random weights (std ``scale / sqrt(fan_in)``), zero biases."""

    def draw(fan_in: int, shape: tuple[int, int]) -> np.ndarray:
        sd = scale / np.sqrt(fan_in)
        if dist == "normal":
            return sd * rng.standard_normal(shape)
        return rng.uniform(-np.sqrt(3.0) * sd, np.sqrt(3.0) * sd, shape)

    return MLPWeights(
        draw(n_in, (n_in, n_hidden)),
        np.zeros(n_hidden),
        draw(n_hidden, (n_hidden, n_out)),
        np.zeros(n_out),
    )


def forward(w: MLPWeights, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(hidden activations (N, H), outputs (N, n_out))."""
    h = _sigmoid(X @ w.w1 + w.b1)
    return h, _sigmoid(h @ w.w2 + w.b2)


def predict(w: MLPWeights, X: np.ndarray) -> np.ndarray:
    return forward(w, X)[1]


def loss_and_grads(
    w: MLPWeights, X: np.ndarray, T: np.ndarray, *, flat_spot: float = 0.0
) -> tuple[float, MLPWeights]:
    """Loss ``mean_n 0.5 sum_k (y_nk - t_nk)^2`` and its gradient, by backpropagation.

    ``flat_spot > 0`` adds that constant to the output units' sigmoid derivative, so that an
    output saturated at the wrong value still learns (Fahlman 1988); the result is then no
    longer the exact gradient.
    """
    h, y = forward(w, X)
    return _backward(w, X, T, h, y, flat_spot)


def _backward(
    w: MLPWeights,
    X: np.ndarray,
    T: np.ndarray,
    h: np.ndarray,
    y: np.ndarray,
    flat_spot: float = 0.0,
) -> tuple[float, MLPWeights]:
    n = X.shape[0]
    e = y - T
    loss = 0.5 * float(np.sum(e * e)) / n
    d2 = e * (y * (1.0 - y) + flat_spot) / n  # delta at the output pre-activations
    d1 = (d2 @ w.w2.T) * h * (1.0 - h)
    return loss, MLPWeights(X.T @ d1, d1.sum(axis=0), h.T @ d2, d2.sum(axis=0))


def momentum_step(
    w: MLPWeights, v: MLPWeights, g: MLPWeights, *, lr: float, momentum: float
) -> tuple[MLPWeights, MLPWeights]:
    """Classic momentum: ``v <- momentum v - lr g``; ``w <- w + v``. Returns new (w, v)."""
    v = v.map(lambda vi, gi: momentum * vi - lr * gi, g)
    return w.map(np.add, v), v


def train_epochs(
    w: MLPWeights,
    v: MLPWeights,
    X: np.ndarray,
    T: np.ndarray,
    *,
    lr: float,
    momentum: float,
    max_epochs: int,
    tolerance: float | None = 0.4,
    flat_spot: float = 0.0,
    accept: str = "max_error",
) -> tuple[MLPWeights, MLPWeights, FitResult]:
    """Full-batch epochs until every output is within ``tolerance`` of its target, or the cap
    (``accept="bit_rate"``: until at most a share ``tolerance`` of the outputs is on the wrong
    side of 0.5).

    The acceptance test reads the forward pass that the epoch's gradient uses, so it costs
    nothing extra; when it passes, that epoch's update is not applied. ``tolerance=None`` runs
    all ``max_epochs``.
    """
    w = w.copy()
    v = v.copy()
    loss, max_err = float("nan"), float("nan")
    for epoch in range(max_epochs + 1):
        h, y = forward(w, X)
        max_err = float(np.max(np.abs(y - T))) if X.shape[0] else 0.0
        if accept == "bit_rate":
            ok = X.shape[0] == 0 or np.mean((y >= 0.5) != (T >= 0.5)) <= (tolerance or 0.0)
        else:
            ok = max_err < (tolerance or 0.0)
        if tolerance is not None and ok:
            loss = 0.5 * float(np.sum((y - T) ** 2)) / max(X.shape[0], 1)
            return w, v, FitResult(epoch, True, loss, max_err)
        if epoch == max_epochs:
            loss = 0.5 * float(np.sum((y - T) ** 2)) / max(X.shape[0], 1)
            break
        loss, g = _backward(w, X, T, h, y, flat_spot)
        # In place: the same arithmetic as momentum_step, without reallocating per epoch.
        for wi, vi, gi in zip(w, v, g):
            vi *= momentum
            vi -= lr * gi
            wi += vi
    return w, v, FitResult(max_epochs, False, loss, max_err)


@njit(cache=True)
def _sig(a: float) -> float:
    if a < -60.0:
        a = -60.0
    elif a > 60.0:
        a = 60.0
    return 1.0 / (1.0 + np.exp(-a))


@njit(cache=True)
def _forward_row(
    w1: np.ndarray,
    b1: np.ndarray,
    w2: np.ndarray,
    b2: np.ndarray,
    x: np.ndarray,
    h: np.ndarray,
    y: np.ndarray,
) -> None:
    """One example's forward pass into ``h`` and ``y`` (zero inputs skipped: one-hot codes)."""
    n_hid = h.shape[0]
    n_out = y.shape[0]
    for j in range(n_hid):
        h[j] = b1[j]
    for i in range(x.shape[0]):
        xi = x[i]
        if xi != 0.0:
            for j in range(n_hid):
                h[j] += xi * w1[i, j]
    for j in range(n_hid):
        h[j] = _sig(h[j])
    for k in range(n_out):
        y[k] = b2[k]
    for j in range(n_hid):
        for k in range(n_out):
            y[k] += h[j] * w2[j, k]
    for k in range(n_out):
        y[k] = _sig(y[k])


@njit(cache=True)
def _online_kernel(  # noqa: ANN202
    w1: np.ndarray,
    b1: np.ndarray,
    w2: np.ndarray,
    b2: np.ndarray,
    v1: np.ndarray,
    c1: np.ndarray,
    v2: np.ndarray,
    c2: np.ndarray,
    X: np.ndarray,
    T: np.ndarray,
    lr: float,
    mom: float,
    max_epochs: int,
    tol: float,
    flat: float,
    seed: int,
    by_bits: bool,
):
    """In place: per-example momentum steps until every output is within ``tol`` (tol < 0:
    never) or ``max_epochs``; ``by_bits``: until at most a share ``tol`` of the outputs is on
    the wrong side of 0.5. Returns (epochs, accepted, loss, max_error). The order of each
    epoch is a Fisher-Yates shuffle driven by a splitmix64 stream seeded with ``seed``."""
    n, n_in = X.shape
    n_hid = w1.shape[1]
    n_out = w2.shape[1]
    h = np.empty(n_hid)
    y = np.empty(n_out)
    d2 = np.empty(n_out)
    d1 = np.empty(n_hid)
    order = np.arange(n)
    state = np.uint64(seed)
    loss = 0.0
    max_err = 0.0
    for epoch in range(max_epochs + 1):
        # the acceptance test on the weights as they stand (a forward pass over the set)
        loss = 0.0
        max_err = 0.0
        wrong = 0
        for r in range(n):
            _forward_row(w1, b1, w2, b2, X[r], h, y)
            for k in range(n_out):
                e = y[k] - T[r, k]
                if (e + T[r, k] >= 0.5) != (T[r, k] >= 0.5):
                    wrong += 1
                loss += 0.5 * e * e
                if abs(e) > max_err:
                    max_err = abs(e)
        loss /= max(n, 1)
        if tol >= 0.0 and by_bits and wrong <= tol * n * n_out:
            return epoch, True, loss, max_err
        if tol >= 0.0 and not by_bits and max_err < tol:
            return epoch, True, loss, max_err
        if epoch == max_epochs:
            break
        for r in range(n - 1, 0, -1):  # Fisher-Yates with splitmix64
            state += np.uint64(0x9E3779B97F4A7C15)
            z = state
            z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
            z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
            z = z ^ (z >> np.uint64(31))
            q = int(z % np.uint64(r + 1))
            order[r], order[q] = order[q], order[r]
        for t in range(n):
            r = order[t]
            _forward_row(w1, b1, w2, b2, X[r], h, y)
            for k in range(n_out):
                d2[k] = (y[k] - T[r, k]) * (y[k] * (1.0 - y[k]) + flat)
            for j in range(n_hid):
                a = 0.0
                for k in range(n_out):
                    a += w2[j, k] * d2[k]
                d1[j] = a * h[j] * (1.0 - h[j])
            for j in range(n_hid):
                for k in range(n_out):
                    v2[j, k] = mom * v2[j, k] - lr * h[j] * d2[k]
                    w2[j, k] += v2[j, k]
            for k in range(n_out):
                c2[k] = mom * c2[k] - lr * d2[k]
                b2[k] += c2[k]
            for i in range(n_in):
                xi = X[r, i]
                if mom == 0.0:  # without momentum only the rows of nonzero inputs move
                    if xi != 0.0:
                        for j in range(n_hid):
                            w1[i, j] -= lr * xi * d1[j]
                    continue
                for j in range(n_hid):
                    v1[i, j] = mom * v1[i, j] - lr * xi * d1[j]
                    w1[i, j] += v1[i, j]
            for j in range(n_hid):
                c1[j] = mom * c1[j] - lr * d1[j]
                b1[j] += c1[j]
    return max_epochs, False, loss, max_err


def train_online(
    w: MLPWeights,
    v: MLPWeights,
    X: np.ndarray,
    T: np.ndarray,
    *,
    lr: float,
    momentum: float,
    max_epochs: int,
    tolerance: float | None = 0.4,
    flat_spot: float = 0.0,
    seed: int = 0,
    accept: str = "max_error",
) -> tuple[MLPWeights, MLPWeights, FitResult]:
    """Online backprop: one momentum step per example, a fresh random order every epoch
    (drawn from ``seed``), until every output is within ``tolerance`` (``accept="bit_rate"``:
    until at most a share ``tolerance`` of the outputs is on the wrong side of 0.5) or
    ``max_epochs``.

    The acceptance test reads a forward pass over the whole set before each epoch; when it
    passes, no further epoch runs. Compiled (numba); deterministic given ``seed``.
    """
    w = w.copy()
    v = v.copy()
    X = np.ascontiguousarray(X, dtype=np.float64)
    T = np.ascontiguousarray(T, dtype=np.float64)
    tol = -1.0 if tolerance is None else float(tolerance)
    epochs, ok, loss, max_err = _online_kernel(
        *w,
        *v,
        X,
        T,
        float(lr),
        float(momentum),
        int(max_epochs),
        tol,
        float(flat_spot),
        int(seed) & 0xFFFFFFFFFFFFFFFF,
        accept == "bit_rate",
    )
    return w, v, FitResult(int(epochs), bool(ok), float(loss), float(max_err))


class MLP:
    """A 30-H-24 (by default) sigmoid network that keeps its weights and momentum between fits.

    Deterministic given ``rng`` (used once, for the initial weights). ``predict(X)`` makes it a
    model for :mod:`evobrains.active`'s selection criteria.
    """

    def __init__(
        self,
        n_in: int,
        n_out: int,
        *,
        params: MLPParams | None = None,
        rng: np.random.Generator,
    ) -> None:
        self.params = params if params is not None else MLPParams()
        p = self.params
        self.weights = init_weights(rng, n_in, p.hidden, n_out, scale=p.init_scale, dist=p.init)
        self.velocity = self.weights.map(np.zeros_like)
        self.epochs = 0  # total epochs trained so far

    @property
    def n_in(self) -> int:
        return self.weights.w1.shape[0]

    @property
    def n_out(self) -> int:
        return self.weights.w2.shape[1]

    def predict(self, X: np.ndarray) -> np.ndarray:
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.n_in:
            raise ValueError(f"X: got shape {X.shape}; allowed: (N, {self.n_in})")
        return predict(self.weights, X)

    def fit(
        self,
        X: np.ndarray,
        T: np.ndarray,
        *,
        max_epochs: int,
        tolerance: float | None = 0.4,
        accept: str = "max_error",
    ) -> FitResult:
        """Continue training on ``(X, T)`` (see :func:`train_epochs`, :func:`train_online`)."""
        X = np.asarray(X, dtype=np.float64)
        T = np.asarray(T, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.n_in:
            raise ValueError(f"X: got shape {X.shape}; allowed: (N, {self.n_in})")
        if T.shape != (X.shape[0], self.n_out):
            raise ValueError(f"T: got shape {T.shape}; allowed: ({X.shape[0]}, {self.n_out})")
        kw = {"seed": self.epochs} if self.params.update == "online" else {}
        train = train_online if self.params.update == "online" else train_epochs
        self.weights, self.velocity, res = train(
            self.weights,
            self.velocity,
            X,
            T,
            lr=self.params.learning_rate,
            momentum=self.params.momentum,
            max_epochs=max_epochs,
            tolerance=tolerance,
            flat_spot=self.params.flat_spot,
            accept=accept,
            **kw,
        )
        self.epochs += res.epochs
        return res

    def state(self) -> dict[str, np.ndarray]:
        """Plain arrays (for ``np.savez``): weights, velocity and the epoch count."""
        out = {f"w_{k}": a for k, a in zip(MLPWeights._fields, self.weights)}
        out.update({f"v_{k}": a for k, a in zip(MLPWeights._fields, self.velocity)})
        out["epochs"] = np.array(self.epochs)
        return out

    @classmethod
    def from_state(cls, state: dict[str, np.ndarray], *, params: MLPParams | None = None) -> MLP:
        obj = cls.__new__(cls)
        obj.params = params if params is not None else MLPParams()
        obj.weights = MLPWeights(*(np.array(state[f"w_{k}"]) for k in MLPWeights._fields))
        obj.velocity = MLPWeights(*(np.array(state[f"v_{k}"]) for k in MLPWeights._fields))
        obj.epochs = int(state["epochs"])
        return obj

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
) -> tuple[MLPWeights, MLPWeights, FitResult]:
    """Full-batch epochs until every output is within ``tolerance`` of its target, or the cap.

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
        if tolerance is not None and max_err < tolerance:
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
    ) -> FitResult:
        """Continue training on ``(X, T)`` (see :func:`train_epochs`)."""
        X = np.asarray(X, dtype=np.float64)
        T = np.asarray(T, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.n_in:
            raise ValueError(f"X: got shape {X.shape}; allowed: (N, {self.n_in})")
        if T.shape != (X.shape[0], self.n_out):
            raise ValueError(f"T: got shape {T.shape}; allowed: ({X.shape[0]}, {self.n_out})")
        self.weights, self.velocity, res = train_epochs(
            self.weights,
            self.velocity,
            X,
            T,
            lr=self.params.learning_rate,
            momentum=self.params.momentum,
            max_epochs=max_epochs,
            tolerance=tolerance,
            flat_spot=self.params.flat_spot,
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

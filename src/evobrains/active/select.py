"""Example selection: which labelled candidates are worth training on.

Zhang et al., sec. 2: "the selection component seeks critical examples". By default a critical
example is one the current model gets most wrong (:func:`example_errors`, needs the teacher's
label). Two teacher-free measures serve as alternatives and as GA fitness
(:func:`evobrains.active.evolve_candidates`): :func:`uncertainty`, how undecided the model's
binary outputs are, and :func:`novelty`, the distance from what is already labelled, in any
space (the input grid, or the configuration space of joint angles). The criteria need only a
model with ``predict(X) -> (N, K)`` (or ``(N,)``), so they serve this package's MLP and,
duck-typed, a scikit-learn estimator alike.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

__all__ = [
    "Predictor",
    "example_errors",
    "select_critical",
    "select_random",
    "uncertainty",
    "novelty",
    "CRITERIA",
]


class Predictor(Protocol):
    def predict(self, X: np.ndarray) -> np.ndarray: ...


def example_errors(
    model: Predictor, X: np.ndarray, Y: np.ndarray, *, kind: str = "squared"
) -> np.ndarray:
    """(N,) error of ``model`` on each example.

    ``kind``: ``"squared"``, the sum of squared output errors; ``"bits"``, the number of outputs
    on the wrong side of 0.5 (for binary targets).
    """
    P = np.asarray(model.predict(np.asarray(X)), dtype=np.float64)
    Y = np.asarray(Y, dtype=np.float64)
    P = P.reshape(P.shape[0], -1)
    Y = Y.reshape(Y.shape[0], -1)
    if P.shape != Y.shape:
        raise ValueError(f"predictions: got shape {P.shape}; allowed: the labels' {Y.shape}")
    if kind == "squared":
        return np.sum((P - Y) ** 2, axis=1)
    if kind == "bits":
        return np.sum((P >= 0.5) != (Y >= 0.5), axis=1).astype(np.float64)
    raise ValueError(f"kind: got {kind!r}; allowed: one of 'squared', 'bits'")


def _top_k(err: np.ndarray, k: int) -> np.ndarray:
    # Stable: ties keep the candidates' order, so results do not depend on sort internals.
    return np.argsort(-err, kind="stable")[: max(0, min(k, err.shape[0]))]


def select_critical(
    model: Predictor, X: np.ndarray, Y: np.ndarray, k: int, *, kind: str = "squared"
) -> np.ndarray:
    """Indices of the ``k`` examples with the largest current error, largest first."""
    return _top_k(example_errors(model, X, Y, kind=kind), k)


def select_random(n: int, k: int, rng: np.random.Generator) -> np.ndarray:
    """``k`` of ``n`` indices at random, without replacement (needs no labels)."""
    return rng.permutation(n)[: max(0, min(k, n))]


def uncertainty(model: Predictor, X: np.ndarray) -> np.ndarray:
    """(N,) mean over outputs of ``1 - 2 |y - 0.5|``: 1 when every output sits at 0.5, 0 when
    every output is exactly 0 or 1. Needs no labels (for models with binary targets)."""
    P = np.asarray(model.predict(np.asarray(X)), dtype=np.float64)
    P = P.reshape(P.shape[0], -1)
    return np.mean(1.0 - 2.0 * np.abs(np.clip(P, 0.0, 1.0) - 0.5), axis=1)


def novelty(Z: np.ndarray, Z_ref: np.ndarray) -> np.ndarray:
    """(N,) Euclidean distance from each row of ``Z`` to the nearest row of ``Z_ref``.

    Any space: grid cells of inputs (distance from the training inputs), or joint angles
    scaled to their ranges (distance from the training set in configuration space). With no
    reference rows every point is infinitely new.
    """
    Z = np.asarray(Z, dtype=np.float64)
    Z = Z.reshape(Z.shape[0], -1)
    R = np.asarray(Z_ref, dtype=np.float64).reshape(-1, Z.shape[1])
    if R.shape[0] == 0:
        return np.full(Z.shape[0], np.inf)
    d2 = ((Z[:, None, :] - R[None, :, :]) ** 2).sum(axis=2)
    return np.sqrt(d2.min(axis=1))


# criterion name -> whether it needs the teacher's labels of every candidate
CRITERIA = {"error": True, "random": False}

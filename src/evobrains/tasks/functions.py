"""The ``function`` task: test functions as problems, so that the GA runs without a world.

``gaot_demo`` is GAOT's 1-D demo: maximise f(x) = x + 10 sin(5x) + 7 cos(4x) on [0, 9]
(maximum 24.8554 at x = 7.8567). ``rastrigin`` and ``sphere`` are negated so that higher is
better (maximum 0 at the origin). ``noise_sd`` adds Gaussian noise drawn from each episode
seed: a noisy objective for testing re-evaluation and seeding.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..genome import GenomeLayout, Segment, check_genomes
from ..params import Interval, Options, Params, param
from .base import Task

__all__ = ["FunctionParams", "FunctionProblem", "FUNCTIONS", "TASK"]

FUNCTIONS = {
    # name: (low, high, default dim)
    "gaot_demo": (0.0, 9.0, 1),
    "rastrigin": (-5.12, 5.12, 10),
    "sphere": (-5.0, 5.0, 10),
}


@dataclass(frozen=True)
class FunctionParams(Params):
    name: str = param("gaot_demo", Options(tuple(FUNCTIONS)), "which test function")
    dim: int = param(0, Interval(int, 0, 10_000), "dimension; 0 = the function's default")
    # bounded so that noise of a few sd stays a finite fitness
    noise_sd: float = param(0.0, Interval(float, 0, 1e300), "sd of additive Gaussian noise")

    def _check_fields(self) -> None:
        if self.name == "gaot_demo" and self.dim not in (0, 1):
            self._fail("dim", self.dim, "0 or 1 for gaot_demo (a 1-D function)")


def _value(name: str, x: np.ndarray) -> np.ndarray:
    if name == "gaot_demo":
        v = x[:, 0]
        return v + 10.0 * np.sin(5.0 * v) + 7.0 * np.cos(4.0 * v)
    if name == "rastrigin":
        return -(10.0 * x.shape[1] + np.sum(x * x - 10.0 * np.cos(2.0 * np.pi * x), axis=1))
    return -np.sum(x * x, axis=1)


class FunctionProblem:
    def __init__(self, params: FunctionParams) -> None:
        lo, hi, d = FUNCTIONS[params.name]
        self.params = params
        dim = params.dim or d
        self.layout = GenomeLayout(
            (Segment("x", (dim,), lo, hi, help="the point"),), name=params.name
        )

    def evaluate(self, genomes: np.ndarray, seeds: np.ndarray) -> np.ndarray:
        g = check_genomes(genomes, self.layout)
        seeds = np.asarray(seeds, dtype=np.uint64).reshape(g.shape[0], -1)
        f = np.repeat(_value(self.params.name, g)[:, None], seeds.shape[1], axis=1)
        if self.params.noise_sd > 0:
            for i in range(seeds.shape[0]):
                for k in range(seeds.shape[1]):
                    rng = np.random.default_rng(int(seeds[i, k]))
                    f[i, k] += self.params.noise_sd * rng.standard_normal()
        return f

    def describe(self, genome: np.ndarray) -> dict[str, Any]:
        x = np.asarray(genome, dtype=np.float64).reshape(-1)
        return {
            "function": self.params.name,
            "x": x.tolist(),
            "value": float(_value(self.params.name, x[None, :])[0]),
        }


TASK = Task(
    name="function",
    summary="test functions (GAOT demo, Rastrigin, sphere)",
    sections={"function": FunctionParams},
    build=lambda sections, seed: FunctionProblem(sections["function"]),
)

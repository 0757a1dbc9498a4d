"""The options of the active learning loop (:mod:`.loop`): its methods, the readings of
"critical" and the named variants, and :class:`ActiveParams` (schedule, GA, selection)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..params import Interval, ListOf, Options, Params, param
from .generate import CROSSOVERS, MUTATIONS

__all__ = ["METHODS", "CRITICAL", "VARIANTS", "ActiveParams"]

MAX_COUNT = 1_000_000  # the most of every count below (2**63 would overflow numpy's int64 draws)

# A method is a (source, criterion) pair: where examples come from, how they are chosen.
METHODS: dict[str, tuple[str, str]] = {
    "active": ("ga", "error"),
    "generate": ("ga", "random"),
    "pool": ("pool", "error"),
    "passive": ("pool", "random"),
}
# What makes an example critical (ActiveParams.critical) -> whether the measure needs the
# teacher's label of every point it scores.
CRITICAL: dict[str, bool] = {
    "error": True,  # largest current error of the network (the default reading)
    "config": True,  # teacher's joint angles farthest from the training set's
    "uncertainty": False,  # network outputs nearest 0.5 (no label needed)
    "novelty": False,  # workspace cell farthest from the training inputs
    "config_predicted": False,  # network's predicted angles farthest from the training set's
}
# Named readings the reproduction runs beside the paper's method as read by default: the base
# method and the ActiveParams fields they change (see docs/fidelity.md (robot arm)).
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    # "the example creation component searches in the work space": five generations per round
    # whose fitness is the distance from the training inputs; no teacher query to choose.
    "active-novelty": ("active", {"critical": "novelty", "generations": 5}),
    # "the selection component seeks critical examples in the configuration space": keep the
    # candidates whose (teacher-given) joint angles the training set lacks most; mutation
    # steps of up to 3 cells so that the candidates reach such angles.
    "active-config": ("active", {"critical": "config", "mutation_step": 3}),
}


@dataclass(frozen=True)
class ActiveParams(Params):
    """Schedule, example creation and selection of the Fig. 4 loop."""

    budget: int = param(250, Interval(int, 1, MAX_COUNT), "training examples at the end of a run")
    given: int = param(1, Interval(int, 1, MAX_COUNT), "given examples (start first, then random)")
    start: tuple = param(
        (0, 0, 0),
        ListOf(Interval(int, 0, MAX_COUNT), length=3),
        "grid cell (ix, iy, iz) of the first example; (0, 0, 0) = x, y, z minimal",
    )
    batch: int = param(5, Interval(int, 1, MAX_COUNT), "examples added per round (GA generation)")
    max_epochs: int = param(300, Interval(int, 0, MAX_COUNT), "epoch cap per round")
    tolerance: float = param(
        0.4,
        Interval(float, 0, 1, closed="right"),
        "the acceptable level: every output within this of its target ('max_error'), or at "
        "most this share of outputs on the wrong side of 0.5 ('bit_rate')",
    )
    accept: str = param(
        "max_error",
        Options(("max_error", "bit_rate")),
        "Fig. 4's acceptance test of a round's training (see tolerance)",
    )
    candidates: int = param(20, Interval(int, 1, MAX_COUNT), "GA children per generation")
    crossover: str = param("one_point", Options(tuple(CROSSOVERS)), "crossover of input codes")
    crossover_rate: float = param(0.7, Interval(float, 0, 1), "probability a child is crossed")
    mutation_rate: float = param(
        0.5, Interval(float, 0, 1), "probability a child's mutation moves one coordinate"
    )
    mutation: str = param(
        "step",
        Options(tuple(MUTATIONS)),
        "how a mutation moves the coordinate: 'step' = by 1..mutation_step cells (reflected at "
        "the edge); 'redraw' = to any other cell of its axis (a one-hot gene's bit moves "
        "anywhere)",
    )
    parent_selection: str = param(
        "uniform", Options(("uniform", "error")), "GA parents: uniform or by current error"
    )
    error_kind: str = param(
        "squared",
        Options(("squared", "bits", "angle")),
        "error of an example for the 'error' criterion: 'squared' = sum of squared output "
        "errors; 'bits' = outputs on the wrong side of 0.5; 'angle' = decoded joint angles' "
        "distance from the teacher's (each joint scaled to its range)",
    )
    critical: str = param(
        "error",
        Options(tuple(CRITICAL)),
        "what the selection component keeps (and the GA's fitness): 'error' = largest current "
        "error, teacher labels every candidate; 'config' = teacher's joint angles farthest "
        "from the training set's (teacher labels every candidate); 'uncertainty' = outputs "
        "nearest 0.5; 'novelty' = farthest workspace cell from the training inputs; "
        "'config_predicted' = predicted joint angles farthest from the training set's (the "
        "last three need no teacher: only the kept examples are labelled); used by the "
        "selecting methods (active, pool)",
    )
    generations: int = param(
        1,
        Interval(int, 1, MAX_COUNT),
        "GA generations per round: the population (seeded from the training inputs) evolves "
        "under the 'critical' measure as fitness, keeping the 'candidates' fittest; only the "
        "final population is a candidate set (1 = one generation of children); active only",
    )
    mutation_step: int = param(
        1,
        Interval(int, 1, MAX_COUNT),
        "largest mutation step, grid cells (size uniform in 1..this)",
    )

    def _check_fields(self) -> None:
        if self.given > self.budget:
            self._fail("given", self.given, f"at most budget ({self.budget})")

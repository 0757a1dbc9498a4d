"""The active learning procedure of Zhang et al., Fig. 4, and its baselines, on one schedule.

Fig. 4, as read here (docs/fidelity.md (robot arm)):

1. initialise the network with random weights; the training set holds the first given example;
2. train (backpropagation with momentum) until the error is acceptable or an epoch cap;
3. if given examples are left, take the next ``batch`` of them;
4. otherwise create candidate inputs with a GA whose chromosomes are the training inputs
   (:mod:`.generate`), let the teacher label them, and let the selection component add the
   ``batch`` critical ones (:mod:`.select`); go to 2 until ``budget`` examples are trained.

A *method* is a (source, criterion) pair and every method runs the same schedule (start
example, batch, epoch cap, acceptance test, network initialisation), so differences come from
where examples come from and how they are chosen:

============  ======  =========  ==================================================
method        source  criterion  teacher asked about
============  ======  =========  ==================================================
active        ga      error      every GA candidate (to know its error)
generate      ga      random     only the chosen candidates
pool          pool    error      every point of the pool (all 1000 targets)
passive       pool    random     only the chosen points (random grid points)
============  ======  =========  ==================================================

The paper's method admits other readings of its GA and of "critical" (docs/fidelity.md (robot arm));
they are options of :class:`ActiveParams` (``critical``, ``generations``, ``mutation_step``)
whose defaults are the reading above, and :data:`VARIANTS` names the ones the reproduction runs
(``run_method("active-uncertainty", ...)`` is ``active`` with those options).

Training examples and teacher queries (distinct targets labelled) are counted separately.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from ..brains.mlp import MLP, MLPParams
from ..params import Interval, ListOf, Options, Params, param
from ..seeding import ACTIVE, generator
from ..worlds.arm import Arm, Teacher
from .generate import CROSSOVERS, MUTATIONS, evolve_candidates, generate_candidates
from .select import CRITERIA, example_errors, novelty, select_random, uncertainty

__all__ = [
    "METHODS",
    "VARIANTS",
    "CRITICAL",
    "ActiveParams",
    "ActiveResult",
    "generalisation",
    "run_method",
]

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
# Fixed forever: a method's stream counter (changing one changes every run's results).
_METHOD_STREAM = {"active": 1, "generate": 2, "pool": 3, "passive": 4}


@dataclass(frozen=True)
class ActiveParams(Params):
    """Schedule, example creation and selection of the Fig. 4 loop."""

    budget: int = param(250, Interval(int, 1, None), "training examples at the end of a run")
    given: int = param(1, Interval(int, 1, None), "given examples (start first, then random)")
    start: tuple = param(
        (0, 0, 0),
        ListOf(Interval(int, 0, None), length=3),
        "grid cell (ix, iy, iz) of the first example; (0, 0, 0) = x, y, z minimal",
    )
    batch: int = param(5, Interval(int, 1, None), "examples added per round (GA generation)")
    max_epochs: int = param(300, Interval(int, 0, None), "epoch cap per round")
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
    candidates: int = param(20, Interval(int, 1, None), "GA children per generation")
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
        Interval(int, 1, None),
        "GA generations per round: the population (seeded from the training inputs) evolves "
        "under the 'critical' measure as fitness, keeping the 'candidates' fittest; only the "
        "final population is a candidate set (1 = one generation of children); active only",
    )
    mutation_step: int = param(
        1, Interval(int, 1, None), "largest mutation step, grid cells (size uniform in 1..this)"
    )

    def _check_fields(self) -> None:
        if self.given > self.budget:
            self._fail("given", self.given, f"at most budget ({self.budget})")


def generalisation(arm: Arm, model: Any, idx: np.ndarray | None = None) -> dict[str, float]:
    """Errors of ``model`` on targets ``idx`` (default: all grid points).

    ``bit_error_rate``: fraction of output bits on the wrong side of 0.5; ``angle_error_deg``:
    mean |decoded - true| over joints and targets; ``hand_error_mm``: mean distance between
    the target and the hand placed by forward kinematics of the decoded angles.
    """
    idx = arm.grid_indices() if idx is None else idx
    pos = arm.positions(idx)
    ang = arm.inverse_kinematics(pos)
    code = arm.encode_angles(ang)
    Y = np.asarray(model.predict(arm.encode_inputs(idx)))
    dec = arm.decode_angles(Y)
    hand = np.linalg.norm(arm.forward_kinematics(dec) - pos, axis=1)
    return {
        "bit_error_rate": float(np.mean((Y >= 0.5) != (code >= 0.5))),
        "angle_error_deg": float(np.mean(np.abs(dec - ang))),
        "hand_error_mm": float(hand.mean()),
    }


@dataclass
class ActiveResult:
    """What one run did. ``rounds`` has one row per training round; ``examples`` one per
    training example, in order of arrival."""

    method: str
    seed: int
    rounds: list[dict[str, float]] = field(default_factory=list)
    examples: list[dict[str, float]] = field(default_factory=list)
    queries: int = 0
    teacher_calls: int = 0
    wall_s: float = 0.0
    query_order: list[int] = field(default_factory=list)  # target ids, order of first query

    def example_ids(self) -> np.ndarray:
        return np.array([int(e["target"]) for e in self.examples], dtype=np.int64)

    def curve(self, key: str, n: np.ndarray) -> np.ndarray:
        """``key`` after training on at most ``n`` examples (step interpolation), per ``n``."""
        ns = np.array([r["examples"] for r in self.rounds])
        vs = np.array([r[key] for r in self.rounds])
        pos = np.searchsorted(ns, np.asarray(n), side="right") - 1
        return np.where(pos >= 0, vs[np.clip(pos, 0, None)], np.nan)

    def summary(self) -> dict[str, Any]:
        last = self.rounds[-1] if self.rounds else {}
        return {
            "method": self.method,
            "seed": self.seed,
            "examples": len(self.examples),
            "queries": self.queries,
            "teacher_calls": self.teacher_calls,
            "rounds": len(self.rounds),
            "epochs": int(last.get("epochs", 0)),
            "wall_s": self.wall_s,
            **{k: last[k] for k in ("bit_error_rate", "angle_error_deg", "hand_error_mm")},
        }


def run_method(
    method: str,
    seed: int,
    *,
    arm: Arm | None = None,
    params: ActiveParams | None = None,
    mlp: MLPParams | None = None,
) -> ActiveResult:
    """One run of ``method`` (a key of :data:`METHODS`) with run seed ``seed``.

    The network's initial weights and the given examples come from streams shared by all
    methods, so methods with the same seed differ only in how they get their examples.
    BLAS runs on one thread: the matrices are small, and threads that wait for busy cores
    made an epoch of a 60-hidden network 15 times slower (measured on 2 loaded cores).
    """
    with threadpool_limits(1):
        return _run_method(method, seed, arm=arm, params=params, mlp=mlp)


def _run_method(
    method: str,
    seed: int,
    *,
    arm: Arm | None,
    params: ActiveParams | None,
    mlp: MLPParams | None,
) -> ActiveResult:
    name = method
    if method in VARIANTS:
        method, changes = VARIANTS[method]
        params = (params if params is not None else ActiveParams()).replace(**changes)
    if method not in METHODS:
        allowed = ", ".join([*METHODS, *VARIANTS])
        raise ValueError(f"method: got {method!r}; allowed: one of {allowed}")
    t0 = time.perf_counter()
    arm = arm if arm is not None else Arm()
    p = params if params is not None else ActiveParams()
    source, criterion = METHODS[method]
    if p.budget > arm.n_targets:
        raise ValueError(f"budget: got {p.budget}; allowed: at most {arm.n_targets} targets")
    start = arm.check_indices(np.array([p.start]))

    net = MLP(arm.n_inputs, arm.n_outputs, params=mlp, rng=generator(seed, ACTIVE, 0))
    rng = generator(seed, ACTIVE, _METHOD_STREAM[method])
    teacher = Teacher(arm)
    grid = arm.grid_indices()
    start_id = int(arm.target_ids(start)[0])
    others = generator(seed, ACTIVE, 5).permutation(np.delete(np.arange(arm.n_targets), start_id))
    given = [start_id, *others[: p.given - 1].tolist()]

    ids: list[int] = []
    in_set = np.zeros(arm.n_targets, dtype=bool)
    X = np.empty((0, arm.n_inputs))
    T = np.empty((0, arm.n_outputs))
    A = np.empty((0, 4))  # the training set's joint angles (deg), as the teacher gave them
    res = ActiveResult(method=name, seed=seed)
    span = arm.angle_high - arm.angle_low

    def errors(Xc: np.ndarray, ang: np.ndarray, code: np.ndarray) -> np.ndarray:
        """The network's error on examples (inputs, teacher's angles, teacher's codes)."""
        if p.error_kind == "angle":
            guess = arm.decode_angles(net.predict(Xc))
            return np.abs((guess - ang) / span).sum(axis=1)
        return example_errors(net, Xc, code, kind=p.error_kind)

    def criticality(cells: np.ndarray) -> np.ndarray:
        """``p.critical`` of candidate cells (larger = more critical); may ask the teacher."""
        Xc = arm.encode_inputs(cells)
        if p.critical == "error":
            return errors(Xc, *teacher(cells))
        if p.critical == "config":
            return novelty((teacher(cells)[0] - arm.angle_low) / span, (A - arm.angle_low) / span)
        if p.critical == "uncertainty":
            return uncertainty(net, Xc)
        if p.critical == "novelty":
            return novelty(cells, grid[ids])
        guess = arm.decode_angles(net.predict(Xc))  # config_predicted
        return novelty((guess - arm.angle_low) / span, (A - arm.angle_low) / span)

    def add(new_ids: list[int], how: str, rnd: int) -> None:
        nonlocal X, T, A
        new_idx = grid[new_ids]
        ang, code = teacher(new_idx)
        for t in new_ids:
            # Distance (mm) to the nearest example already trained: the size of a 'jump'.
            if ids:
                d = np.linalg.norm(grid[ids] - grid[t], axis=1).min() * arm.p.grid_step
                cheb = int(np.abs(grid[ids] - grid[t]).max(axis=1).min())
            else:
                d, cheb = 0.0, 0
            res.examples.append(
                {
                    "order": len(ids),
                    "round": rnd,
                    "target": t,
                    "ix": int(grid[t, 0]),
                    "iy": int(grid[t, 1]),
                    "iz": int(grid[t, 2]),
                    "source": how,
                    "nearest_mm": float(d),
                    "nearest_cells": cheb,
                    "queries_before": teacher.queries,
                }
            )
            ids.append(t)
        in_set[new_ids] = True
        X = np.vstack([X, arm.encode_inputs(new_idx)])
        T = np.vstack([T, code])
        A = np.vstack([A, ang])

    add(given[:1], "given", 0)
    queue = given[1:]
    rnd = 0
    while True:
        fit = net.fit(X, T, max_epochs=p.max_epochs, tolerance=p.tolerance, accept=p.accept)
        gen = generalisation(arm, net)
        res.rounds.append(
            {
                "round": rnd,
                "examples": len(ids),
                "queries": teacher.queries,
                "epochs": net.epochs,
                "round_epochs": fit.epochs,
                "accepted": int(fit.accepted),
                "train_loss": fit.loss,
                "train_max_error": fit.max_error,
                **gen,
            }
        )
        if len(ids) >= p.budget:
            break
        rnd += 1
        k = min(p.batch, p.budget - len(ids))
        if queue:  # given examples first, while any are left
            take, queue = queue[:k], queue[k:]
            add(take, "given", rnd)
            continue
        ga = {
            "crossover": p.crossover,
            "crossover_rate": p.crossover_rate,
            "mutation_rate": p.mutation_rate,
            "mutation_step": p.mutation_step,
            "mutation": p.mutation,
        }
        weights = None
        if source == "ga" and p.parent_selection == "error":
            weights = errors(X, A, T) + 1e-12
        if source == "ga" and CRITERIA[criterion]:
            # Create and select in one: the GA evolves under the critical measure as fitness
            # (one generation by default), the 'batch' fittest of its final population join.
            cand, _ = evolve_candidates(
                grid[ids],
                criticality,
                shape=arm.grid_shape,
                n=max(p.candidates, k),
                generations=p.generations,
                rng=rng,
                parent_weights=weights,
                **ga,
            )
            chosen = arm.target_ids(cand[:k]) if len(cand) else np.empty(0, dtype=np.int64)
        elif source == "ga":
            cand = generate_candidates(
                grid[ids],
                shape=arm.grid_shape,
                n=max(p.candidates, k),
                rng=rng,
                parent_weights=weights,
                **ga,
            )
            cand_ids = arm.target_ids(cand)
            chosen = cand_ids[select_random(cand_ids.size, k, rng)]
        else:
            cand_ids = np.flatnonzero(~in_set)
            if CRITERIA[criterion]:  # the whole pool is scored (labelled, if the measure asks)
                score = criticality(grid[cand_ids])
                chosen = cand_ids[np.argsort(-score, kind="stable")[:k]]
            else:
                chosen = cand_ids[select_random(cand_ids.size, k, rng)]
        if chosen.size == 0:
            break
        add(chosen.tolist(), source, rnd)

    res.queries = teacher.queries
    res.teacher_calls = teacher.calls
    res.query_order = teacher.asked.tolist()
    res.wall_s = time.perf_counter() - t0
    return res

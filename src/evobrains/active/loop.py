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
from ..seeding import ACTIVE, generator, generator_from_state
from ..worlds.arm import Arm, Teacher
from .generate import evolve_candidates, generate_candidates
from .options import METHODS, VARIANTS, ActiveParams
from .select import CRITERIA, example_errors, novelty, select_random, uncertainty

__all__ = ["ActiveLoop", "ActiveResult", "generalisation", "run_method"]

# Fixed forever: a method's stream counter (changing one changes every run's results).
_METHOD_STREAM = {"active": 1, "generate": 2, "pool": 3, "passive": 4}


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
    """One run of ``method`` (a key of :data:`METHODS` or :data:`VARIANTS`) with run seed
    ``seed``, all rounds in one call (:class:`ActiveLoop` runs it a round at a time).

    The network's initial weights and the given examples come from streams shared by all
    methods, so methods with the same seed differ only in how they get their examples.
    BLAS runs on one thread: the matrices are small, and threads that wait for busy cores
    made an epoch of a 60-hidden network 15 times slower (measured on 2 loaded cores).
    """
    with threadpool_limits(1):
        t0 = time.perf_counter()
        loop = ActiveLoop(method, seed, arm=arm, params=params, mlp=mlp)
        while not loop.done:
            loop.step()
        return loop.result(wall_s=time.perf_counter() - t0)


class ActiveLoop:
    """The Fig. 4 loop of one method and seed, a round at a time, its state explicit.

    A new loop holds the first given example; :meth:`step` runs one round (the next examples,
    then training) until :attr:`done`. Everything that decides what follows is in
    :meth:`state` (the network's weights and momentum, the training set, the queue of given
    examples, the generator's state, the teacher's log, the rows so far), so a loop rebuilt by
    :meth:`from_state` continues to the same result, bit for bit, as one never stopped.
    The caller limits BLAS threads (:func:`run_method` does).
    """

    def __init__(
        self,
        method: str,
        seed: int,
        *,
        arm: Arm | None = None,
        params: ActiveParams | None = None,
        mlp: MLPParams | None = None,
    ) -> None:
        self.name = method
        if method in VARIANTS:
            method, changes = VARIANTS[method]
            params = (params if params is not None else ActiveParams()).replace(**changes)
        if method not in METHODS:
            allowed = ", ".join([*METHODS, *VARIANTS])
            raise ValueError(f"method: got {method!r}; allowed: one of {allowed}")
        self.method, self.seed = method, seed
        self.arm = arm = arm if arm is not None else Arm()
        self.p = p = params if params is not None else ActiveParams()
        self.source, self.criterion = METHODS[method]
        if p.budget > arm.n_targets:
            raise ValueError(f"budget: got {p.budget}; allowed: at most {arm.n_targets} targets")
        start = arm.check_indices(np.array([p.start]))
        self.grid = arm.grid_indices()
        self.span = arm.angle_high - arm.angle_low

        self.net = MLP(arm.n_inputs, arm.n_outputs, params=mlp, rng=generator(seed, ACTIVE, 0))
        self.rng = generator(seed, ACTIVE, _METHOD_STREAM[method])
        self.teacher = Teacher(arm)
        start_id = int(arm.target_ids(start)[0])
        others = generator(seed, ACTIVE, 5).permutation(
            np.delete(np.arange(arm.n_targets), start_id)
        )
        given = [start_id, *others[: p.given - 1].tolist()]
        self.ids: list[int] = []
        self.in_set = np.zeros(arm.n_targets, dtype=bool)
        self.X = np.empty((0, arm.n_inputs))
        self.T = np.empty((0, arm.n_outputs))
        self.A = np.empty((0, 4))  # the training set's joint angles (deg), as the teacher gave
        self.rounds: list[dict[str, Any]] = []
        self.examples: list[dict[str, Any]] = []
        self.queue = given[1:]  # given examples not yet trained, taken before any search
        self.exhausted = False  # the search found no new example: the run ends early
        self._add(given[:1], "given", 0)

    @property
    def done(self) -> bool:
        return self.exhausted or (bool(self.rounds) and len(self.ids) >= self.p.budget)

    def step(self) -> dict[str, Any] | None:
        """One round: its new examples (the first round has the start example), training,
        the round's row (also appended to :attr:`rounds`); None if no new example was found."""
        if self.done:
            raise RuntimeError("the loop is done")
        rnd = len(self.rounds)
        if rnd:
            k = min(self.p.batch, self.p.budget - len(self.ids))
            if self.queue:  # given examples first, while any are left
                take, self.queue = self.queue[:k], self.queue[k:]
                self._add(take, "given", rnd)
            else:
                chosen = self._choose(k)
                if chosen.size == 0:
                    self.exhausted = True
                    return None
                self._add(chosen.tolist(), self.source, rnd)
        p = self.p
        fit = self.net.fit(self.X, self.T, max_epochs=p.max_epochs, tolerance=p.tolerance,
                           accept=p.accept)  # fmt: skip
        row = {
            "round": rnd,
            "examples": len(self.ids),
            "queries": self.teacher.queries,
            "epochs": self.net.epochs,
            "round_epochs": fit.epochs,
            "accepted": int(fit.accepted),
            "train_loss": fit.loss,
            "train_max_error": fit.max_error,
            **generalisation(self.arm, self.net),
        }
        self.rounds.append(row)
        return row

    def result(self, *, wall_s: float = 0.0) -> ActiveResult:
        return ActiveResult(
            method=self.name,
            seed=self.seed,
            rounds=list(self.rounds),
            examples=list(self.examples),
            queries=self.teacher.queries,
            teacher_calls=self.teacher.calls,
            wall_s=wall_s,
            query_order=self.teacher.asked.tolist(),
        )

    # -- state ---------------------------------------------------------------------------------
    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """(arrays, JSON-able meta) of the loop as it stands (for a checkpoint)."""
        arrays = {f"net_{k}": np.asarray(v) for k, v in self.net.state().items()}
        arrays.update(
            ids=np.array(self.ids, dtype=np.int64),
            inputs=self.X,
            targets=self.T,
            angles=self.A,
            queue=np.array(self.queue, dtype=np.int64),
            teacher_asked=self.teacher.asked,
        )
        meta = {
            "method": self.name,
            "seed": self.seed,
            "rng": self.rng.bit_generator.state,
            "teacher_calls": self.teacher.calls,
            "exhausted": self.exhausted,
            # copies: a later round must not change a state already taken
            "rounds": list(self.rounds),
            "examples": list(self.examples),
        }
        return arrays, meta

    @classmethod
    def from_state(
        cls,
        arrays: dict[str, np.ndarray],
        meta: dict[str, Any],
        *,
        arm: Arm | None = None,
        params: ActiveParams | None = None,
        mlp: MLPParams | None = None,
    ) -> ActiveLoop:
        """The loop that :meth:`state` saw, with the settings it ran under."""
        loop = cls(meta["method"], int(meta["seed"]), arm=arm, params=params, mlp=mlp)
        net = {k[4:]: v for k, v in arrays.items() if k.startswith("net_")}
        loop.net = MLP.from_state(net, params=loop.net.params)
        loop.rng = generator_from_state(meta["rng"])
        loop.teacher.restore(arrays["teacher_asked"], meta["teacher_calls"])
        loop.ids = arrays["ids"].tolist()
        loop.in_set[:] = False
        loop.in_set[loop.ids] = True
        # fresh copies: arrays read from a file need not be aligned as computed ones are
        loop.X, loop.T, loop.A = (np.array(arrays[k], dtype=np.float64)
                                  for k in ("inputs", "targets", "angles"))  # fmt: skip
        loop.queue = arrays["queue"].tolist()
        loop.exhausted = bool(meta["exhausted"])
        loop.rounds = [dict(r) for r in meta["rounds"]]
        loop.examples = [dict(e) for e in meta["examples"]]
        return loop

    # -- the round's pieces ----------------------------------------------------------------
    def _errors(self, Xc: np.ndarray, ang: np.ndarray, code: np.ndarray) -> np.ndarray:
        """The network's error on examples (inputs, teacher's angles, teacher's codes)."""
        if self.p.error_kind == "angle":
            guess = self.arm.decode_angles(self.net.predict(Xc))
            return np.abs((guess - ang) / self.span).sum(axis=1)
        return example_errors(self.net, Xc, code, kind=self.p.error_kind)

    def _criticality(self, cells: np.ndarray) -> np.ndarray:
        """``p.critical`` of candidate cells (larger = more critical); may ask the teacher."""
        arm, span, A, crit = self.arm, self.span, self.A, self.p.critical
        Xc = arm.encode_inputs(cells)
        if crit == "error":
            return self._errors(Xc, *self.teacher(cells))
        if crit == "config":
            angles = self.teacher(cells)[0]
            return novelty((angles - arm.angle_low) / span, (A - arm.angle_low) / span)
        if crit == "uncertainty":
            return uncertainty(self.net, Xc)
        if crit == "novelty":
            return novelty(cells, self.grid[self.ids])
        guess = arm.decode_angles(self.net.predict(Xc))  # config_predicted
        return novelty((guess - arm.angle_low) / span, (A - arm.angle_low) / span)

    def _choose(self, k: int) -> np.ndarray:
        """The next ``k`` example ids from the method's source by its criterion."""
        p, grid, arm, rng = self.p, self.grid, self.arm, self.rng
        ga = {
            "crossover": p.crossover,
            "crossover_rate": p.crossover_rate,
            "mutation_rate": p.mutation_rate,
            "mutation_step": p.mutation_step,
            "mutation": p.mutation,
        }
        weights = None
        if self.source == "ga" and p.parent_selection == "error":
            weights = self._errors(self.X, self.A, self.T) + 1e-12
        if self.source == "ga" and CRITERIA[self.criterion]:
            # Create and select in one: the GA evolves under the critical measure as fitness
            # (one generation by default), the 'batch' fittest of its final population join.
            cand, _ = evolve_candidates(
                grid[self.ids],
                self._criticality,
                shape=arm.grid_shape,
                n=max(p.candidates, k),
                generations=p.generations,
                rng=rng,
                parent_weights=weights,
                **ga,
            )
            return arm.target_ids(cand[:k]) if len(cand) else np.empty(0, dtype=np.int64)
        if self.source == "ga":
            cand = generate_candidates(
                grid[self.ids],
                shape=arm.grid_shape,
                n=max(p.candidates, k),
                rng=rng,
                parent_weights=weights,
                **ga,
            )
            cand_ids = arm.target_ids(cand)
            return cand_ids[select_random(cand_ids.size, k, rng)]
        cand_ids = np.flatnonzero(~self.in_set)
        if CRITERIA[self.criterion]:  # the whole pool is scored (labelled, if the measure asks)
            score = self._criticality(grid[cand_ids])
            return cand_ids[np.argsort(-score, kind="stable")[:k]]
        return cand_ids[select_random(cand_ids.size, k, rng)]

    def _add(self, new_ids: list[int], how: str, rnd: int) -> None:
        grid, arm = self.grid, self.arm
        new_idx = grid[new_ids]
        ang, code = self.teacher(new_idx)
        for t in new_ids:
            # Distance (mm) to the nearest example already trained: the size of a 'jump'.
            if self.ids:
                d = np.linalg.norm(grid[self.ids] - grid[t], axis=1).min() * arm.p.grid_step
                cheb = int(np.abs(grid[self.ids] - grid[t]).max(axis=1).min())
            else:
                d, cheb = 0.0, 0
            self.examples.append(
                {
                    "order": len(self.ids),
                    "round": rnd,
                    "target": t,
                    "ix": int(grid[t, 0]),
                    "iy": int(grid[t, 1]),
                    "iz": int(grid[t, 2]),
                    "source": how,
                    "nearest_mm": float(d),
                    "nearest_cells": cheb,
                    "queries_before": self.teacher.queries,
                }
            )
            self.ids.append(t)
        self.in_set[new_ids] = True
        self.X = np.vstack([self.X, arm.encode_inputs(new_idx)])
        self.T = np.vstack([self.T, code])
        self.A = np.vstack([self.A, ang])

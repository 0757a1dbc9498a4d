"""Collective table transport (Zhang et al., sec. 3-4): a team of multinet robots.

The spec sheet is :class:`TransportProblem`'s docstring.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...brains.multinet import (
    SCALARS,
    MultinetParams,
    build_topology,
    decode_genomes,
    multinet_layout,
)
from ...genome import check_genomes
from ...params import Boolean, Derived, Interval, Params, param
from . import physics as K
from . import reference
from .brain_rollout import evaluate_kernel, rollout
from .physics import STAT_NAMES, TransportConsts

__all__ = ["TransportParams", "TransportProblem", "STAT_NAMES"]


_POS = Interval(float, 0, None)
MAX_FITNESS = 1e300  # room for sums over robots and episodes


@dataclass(frozen=True)
class TransportParams(Params):
    width: int = param(24, Interval(int, 3, 4096), "grid width, cells")
    height: int = param(24, Interval(int, 3, 4096), "grid height, cells")
    n_robots: int = param(4, Interval(int, 1, 64), "robots in the team")
    steps: int = param(50, Interval(int, 1, 100_000), "moves per episode")
    start_rows: int = param(2, Interval(int, 1, 4096), "rows of the start box, cells")
    start_width: int = param(8, Interval(int, 1, 4096), "width of the start box, cells")
    table_width: int = param(4, Interval(int, 1, 4096), "table width, cells")
    table_height: int = param(2, Interval(int, 1, 4096), "table height, cells")
    table_gap: int = param(12, Interval(int, 1, 4096), "rows between start box and table")
    n_obstacles: int = param(3, Interval(int, 0, 64), "obstacles between robots and table")
    obstacle_size: int = param(2, Interval(int, 1, 4096), "side of a square obstacle, cells")
    sensor_range: int = param(6, Interval(int, 1, 4096), "colleague/obstacle detector range, cells")
    sight_range: int = param(10, Interval(int, 1, 4096), "table detector range = sight, cells")
    away_range: int = param(
        4, Interval(int, 0, 4096), "'too far' from the nearest colleague, cells"
    )
    bucket: float = param(100.0, _POS, "points each robot starts with (eq. 10)")
    k_coll: float = param(1.0, _POS, "penalty per collision, points (eq. 7)")
    k_away: float = param(0.5, _POS, "penalty per move too far from colleagues, points (eq. 7)")
    k_sight: float = param(0.5, _POS, "penalty per move with the table out of sight (eq. 7)")
    k_s: float = param(0.02, _POS, "S = k_s x steps moved, per step (eq. 8)")
    s_saturation: float = param(
        1.0,
        Interval(float, 0, 1, closed="right"),
        "S counts the steps moved up to this share of steps (1 = eq. 8, no cap)",
    )
    k_d: float = param(1.0, _POS, "D = k_d x final distance to the table, per cell (eq. 9)")
    carry: bool = param(False, Boolean(), "carrying phase: robots push the table to a goal")
    carry_robots: int = param(2, Interval(int, 1, 64), "carry: pushers needed to move the table")
    goal_distance: int = param(5, Interval(int, 1, 4096), "carry: goal rows beyond the table")
    k_goal: float = param(5.0, _POS, "carry: penalty per cell of table-to-goal distance")

    # the team's fitness, a sum over robots and episodes, stays finite: 1e308 points per
    # collision would make it inf or nan
    derived = (
        Derived(
            "bound on the team's fitness",
            "n_robots * ((bucket + steps * (k_coll + k_away + k_sight)) * k_s * steps "
            "+ (k_d + k_goal) * max(width, height))",
            tuple(
                "n_robots bucket steps k_coll k_away k_sight k_s k_d k_goal width height".split()
            ),
            lambda n, bucket, steps, kc, ka, ks, k_s, k_d, k_goal, w, h: (
                n * ((bucket + steps * (kc + ka + ks)) * k_s * steps + (k_d + k_goal) * max(w, h))
            ),
            Interval(float, 0, MAX_FITNESS),
        ),
    )

    def _check_fields(self) -> None:
        if self.start_width > self.width:
            self._fail("start_width", self.start_width, f"an integer <= width ({self.width})")
        if self.table_width > self.width:
            self._fail("table_width", self.table_width, f"an integer <= width ({self.width})")
        if self.n_robots > self.start_width * self.start_rows:
            self._fail(
                "n_robots",
                self.n_robots,
                f"at most start_width x start_rows = {self.start_width * self.start_rows} "
                "(one robot per start cell)",
            )
        if self.n_obstacles and self.table_gap < self.obstacle_size + 2:
            self._fail(
                "table_gap",
                self.table_gap,
                f"an integer >= obstacle_size + 2 = {self.obstacle_size + 2} "
                "(obstacles stand strictly between robots and table)",
            )
        if self.obstacle_size > max(self.start_width, self.table_width):
            self._fail(
                "obstacle_size",
                self.obstacle_size,
                "an integer <= max(start_width, table_width) (obstacles span their columns)",
            )
        need = self.start_rows + self.table_gap + self.table_height
        need += self.goal_distance if self.carry else 0
        if self.height < need:
            self._fail(
                "height",
                self.height,
                f"an integer >= start_rows + table_gap + table_height"
                f"{' + goal_distance' if self.carry else ''} = {need}",
            )
        if self.carry and self.carry_robots > self.n_robots:
            self._fail(
                "carry_robots", self.carry_robots, f"an integer <= n_robots ({self.n_robots})"
            )

    def consts(self, brain: MultinetParams) -> TransportConsts:
        """The constants the compiled kernels read (:class:`TransportConsts`)."""
        fields = {k: getattr(self, k) for k in TransportConsts._fields if hasattr(self, k)}
        fields.update(
            carry=int(self.carry),
            max_iterations=brain.max_iterations,
            settle_iterations=brain.settle_iterations,
            s_cap=self.s_saturation * self.steps,
        )
        return TransportConsts(**fields)


class TransportProblem:
    """Collective table transport: a cloned team of multinet robots gathers at a table.

    ``evaluate(genomes (N, G), seeds (N, K) uint64) -> (N, K)`` mean team F per episode;
    ``episode_stats`` gives all of :data:`STAT_NAMES`; ``trace(genome, seed)`` records one
    episode and ``reference_trace`` runs the same episode in the pure-Python twin.

    ## Description
    A team of ``n_robots`` robots on a ``width x height`` grid starts in a
    ``start_width x start_rows`` box at the bottom; a ``table_width x table_height`` table stands
    ``table_gap`` rows above it; ``n_obstacles`` square obstacles of side ``obstacle_size`` are
    placed at random in the rows strictly between, in the columns spanned by the start box and
    the table (Fig. 8). The team is homogeneous: one genome's multinet brain is cloned into every
    robot and each clone learns on its own during the episode (sec. 4). With ``carry = true``
    (off in the paper's preset) a carrying phase is added: the table moves one cell when at least
    ``carry_robots`` robots push it the same way, toward a goal ``goal_distance`` rows beyond it.

    ## Observations
    Per robot, 24 values in [0, 1]; sector s = 0..7 is E, NE, N, NW, W, SW,
    S, SE, 45 degrees each; d = Chebyshev distance in cells, 1 = adjacent.

    | index | name | min | max |
    | --- | --- | --- | --- |
    | 0-7 | table detector, sector s: (sight_range + 1 - d) / sight_range | 0 | 1 |
    | 8-15 | colleague detector, sector s: (sensor_range + 1 - d) / sensor_range | 0 | 1 |
    | 16-23 | obstacle detector, sector s: (sensor_range + 1 - d) / sensor_range | 0 | 1 |

    ## Actions
    9: move to one of the 8 neighbouring cells (E, NE, N, NW, W, SW, S, SE) or
    stay (sec. 4). All robots sense the same snapshot; then they move one after another in index
    order. A move into a wall, an obstacle or a colleague is a collision: the robot stays. A move
    into the table is blocked without a penalty (in carry mode it is a push).

    ## Rewards
    Each robot starts with ``bucket`` points. After each move it loses
    ``k_coll`` per collision, ``k_away`` when its nearest colleague is farther than ``away_range``
    and ``k_sight`` when the table is farther than ``sight_range`` (out of sight): A, eq. 7.
    S = ``k_s`` x steps moved (eq. 8), the steps counted up to ``s_saturation`` x ``steps``
    (1 in the paper's preset: no saturation); D = ``k_d`` x final distance to the table (eq. 9);
    F = (bucket - A) x S - D (eq. 10); in carry mode also - ``k_goal`` x the table's distance to
    its goal. An individual's fitness is the mean F of its team's robots. The output layer's
    reinforcement s = (previous penalty - present penalty) / (k_coll + k_away + k_sight).

    ## Start
    Start box column, robot cells (distinct), table column and obstacles are drawn from
    the episode's uint64 seed (splitmix64, :mod:`evobrains.kernels.rng`).

    ## End
    After ``steps`` moves; nothing ends an episode early.

    ## Arguments
    :class:`TransportParams` (table ``[world]``) and
    :class:`~evobrains.brains.multinet.MultinetParams` (table ``[brain]``).
    ``TransportProblem(world: TransportParams, brain: MultinetParams)``.
    """

    def __init__(self, world: TransportParams, brain: MultinetParams) -> None:
        self.world, self.brain = world, brain
        self.layout = multinet_layout(brain)
        self.topology = build_topology(brain, K.N_SENSORS)
        self.consts = world.consts(brain)

    def _topo_args(self) -> tuple:
        t = self.topology
        return (t.rowptr, t.col, t.sign, t.mag, t.v, t.som0, t.hmat)

    def episode_stats(self, genomes: np.ndarray, seeds: np.ndarray) -> np.ndarray:
        """(N, K, len(STAT_NAMES)) statistics, means over each team's robots."""
        g = check_genomes(genomes, self.layout)
        s = np.ascontiguousarray(np.asarray(seeds, dtype=np.uint64).reshape(g.shape[0], -1))
        scal, u0 = decode_genomes(g, self.brain, self.layout)
        return evaluate_kernel(scal, u0, s, self.consts, *self._topo_args())

    def evaluate(self, genomes: np.ndarray, seeds: np.ndarray) -> np.ndarray:
        return self.episode_stats(genomes, seeds)[:, :, K.ST_FITNESS]

    def trace(self, genome: np.ndarray, seed: int) -> dict[str, Any]:
        """One episode, recorded: positions (T+1, R, 2), table (T+1, 2), obstacles (n, 2),
        penalties (T, R, 3) as (collision, away, out of sight), moves, SOM winners and RNN
        iterations (T, R), RNN state of robot 0 (T, n), its SOM winner per RNN iteration
        (T, max_iterations; -1 after settling), per-robot F (R,), and the stats.
        """
        g = check_genomes(genome, self.layout)
        scal, u0 = decode_genomes(g, self.brain, self.layout)
        w, T, R, n = self.world, self.world.steps, self.world.n_robots, self.brain.n_neurons
        rec = {
            "positions": np.zeros((T + 1, R, 2), dtype=np.int64),
            "table": np.zeros((T + 1, 2), dtype=np.int64),
            "penalties": np.zeros((T, R, 3), dtype=np.int64),
            "moves": np.zeros((T, R), dtype=np.int64),
            "som_winner": np.zeros((T, R), dtype=np.int64),
            "iterations": np.zeros((T, R), dtype=np.int64),
            "rnn_state": np.zeros((T, n)),
            "som_winner_per_iteration": np.zeros((T, self.brain.max_iterations), dtype=np.int64),
            "robot_fitness": np.zeros(R),
            "obstacles": np.zeros((w.n_obstacles, 2), dtype=np.int64),
        }
        stats = np.zeros(K.N_STATS)
        rollout(
            scal[0],
            u0[0],
            np.uint64(seed),
            self.consts,
            *self._topo_args(),
            stats,
            *rec.values(),
        )
        rec["stats"] = dict(zip(STAT_NAMES, stats.tolist()))
        rec["table_size"] = (w.table_width, w.table_height)
        rec["obstacle_size"] = w.obstacle_size
        rec["grid"] = (w.width, w.height)
        return rec

    def reference_trace(self, genome: np.ndarray, seed: int) -> dict[str, Any]:
        """The same episode by the pure-Python twin (slow; for tests): positions (T+1, R, 2),
        per-robot F (R,) and robot 0's signed recurrent weights at the end (E,)."""
        g = check_genomes(genome, self.layout)[0]
        return reference.episode(self, g, int(seed))

    def initial_weights(self, genome: np.ndarray) -> np.ndarray:
        """(E,) signed recurrent weights a brain starts with: the topology's patterns scaled
        by the genome's w_exc / w_inh."""
        from ...brains.multinet import S_WEXC, S_WINH

        g = check_genomes(genome, self.layout)
        scal, _ = decode_genomes(g, self.brain, self.layout)
        t = self.topology
        return t.sign * t.mag * np.where(t.sign > 0, scal[0, S_WEXC], scal[0, S_WINH])

    def learned_weights(self, genome: np.ndarray, trace: dict[str, Any]) -> np.ndarray:
        """(E,) signed recurrent weights of robot 0 at the end of a traced episode.

        The kernel applies eq. 3 once per input, with the RNN state it ends that input on,
        which the trace records (``rnn_state``); replaying the same compiled update on those
        states gives the learned weights exactly.
        """
        from ...brains.multinet import S_DECAY, S_HEBB, hebbian_update

        g = check_genomes(genome, self.layout)
        scal, _ = decode_genomes(g, self.brain, self.layout)
        t = self.topology
        w = self.initial_weights(g[0])
        mag = np.abs(w)
        for x in trace["rnn_state"]:
            hebbian_update(
                t.rowptr, t.col, t.sign, mag, w, np.ascontiguousarray(x),
                scal[0, S_HEBB], scal[0, S_DECAY],
            )  # fmt: skip
        return w

    def lyapunov(
        self,
        genome: np.ndarray,
        inputs: np.ndarray,
        *,
        steps: int = 400,
        skip: int = 200,
        weights: np.ndarray | None = None,
    ) -> np.ndarray:
        """Largest Lyapunov exponent of the recurrent layer (weights frozen) for each
        constant input row of ``inputs`` (M, 24); per RNN iteration. ``weights`` (E,): the
        signed recurrent weights to freeze, e.g. :meth:`learned_weights`; default the
        genome's initial ones (:meth:`initial_weights`)."""
        from ...brains.multinet import network_lyapunov

        g = check_genomes(genome, self.layout)
        scal, _ = decode_genomes(g, self.brain, self.layout)
        t = self.topology
        w = self.initial_weights(g[0]) if weights is None else np.asarray(weights, np.float64)
        if w.shape != t.col.shape:
            raise ValueError(f"weights: shape {t.col.shape} expected, got {w.shape}")
        inputs = np.atleast_2d(np.asarray(inputs, dtype=np.float64))
        return np.array(
            [
                network_lyapunov(row, t.v, t.rowptr, t.col, w, scal[0], steps, skip, 1e-8)
                for row in inputs
            ]
        )

    def describe(self, genome: np.ndarray) -> dict[str, Any]:
        g = np.asarray(genome, dtype=np.float64).reshape(-1)
        out: dict[str, Any] = {name: float(self.layout.get(g, name)[0]) for name, *_ in SCALARS}
        out["neurons"] = self.brain.n_neurons
        out["connections"] = int(self.topology.col.size)
        out["som_units"] = self.brain.n_som
        return out

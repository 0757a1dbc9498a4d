"""The Cyber Rodent food-nest-water-nest foraging world (Capi & Doya 2005, sec. 2-3, 5).

Every reading of the paper made here is listed in docs/fidelity.md (Capi & Doya section).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...brains import BRAINS, BrainParams, Packing
from ...genome import check_genomes
from ...params import Boolean, ConfigError, Derived, Interval, ListOf, Options, Params, param, whole
from ...seeding import world_seed
from . import reference
from .brain_rollout import FOOD, N_VISIT_STATS, NEST, POLICIES, WATER, WorldConsts, rollout
from .stats import descriptor
from .training import exchange_food_water, exchanged_episodes, swap_world_episodes

__all__ = [
    "ForagingParams",
    "BehaviourParams",
    "DESCRIPTORS",
    "ForagingProblem",
    "make_world",
    "place_landmarks",
    "LANDMARKS",
    "COLOURS",
]

LANDMARKS = ("food", "water", "nest")  # ids 0, 1, 2
COLOURS = {"food": (1.0, 0.0, 0.0), "water": (0.0, 0.0, 1.0), "nest": (0.0, 1.0, 0.0)}

_pos = Interval(float, 0, None, closed="neither")
_nonneg = Interval(float, 0, None)
MAX_STEPS = 10_000_000  # control steps per episode
MAX_SUBSTEPS = 1_000_000  # physics substeps per control step


def _ratio_count(what: str, num: str, den: str, most: int) -> Derived:
    """A count that is the ratio of two durations, rounded, in [1, most]."""
    return Derived(
        what, f"{num} / {den}", (num, den), lambda a, b: whole(a / b), Interval(int, 1, most)
    )


@dataclass(frozen=True)
class ForagingParams(Params):
    """The ``[world]`` table; defaults are the paper's reading (docs/fidelity.md)."""

    arena_size: float = param(5.0, _pos, "side of the square arena, m")
    landmark_size: float = param(0.05, _pos, "side of each square landmark, m (drawn only)")
    reach_radius: float = param(0.15, _pos, "a visit: robot centre within this of a landmark, m")
    min_distance: float = param(1.8, _nonneg, "least distance between two landmarks, m")
    max_distance: float = param(2.3, _pos, "greatest distance between two landmarks, m")
    view_angle: float = param(
        90.0, Interval(float, 0, 180, closed="right"), "field of view, deg (centred ahead)"
    )
    angle_noise: float = param(0.05, _nonneg, "sd of Gaussian noise on the angle input, [0,1]")
    tactile_units: int = param(3, Options((3, 2)), "3: food, water, nest; 2: food, water")
    nest_reward: bool = param(True, Boolean(), "nest visits rewarded +1/-1 (false: 0)")
    sequence_start: str = param(
        "food", Options(("food", "nest")), "first goal of the F-N-W-N cycle"
    )
    environment: str = param(
        "fixed", Options(("fixed", "changing")), "changing: food/water move at T/3, back at 2T/3"
    )
    change: str = param(
        "swap", Options(("swap", "relocate")), "changing: swap food and water, or new positions"
    )
    lifetime: float = param(100.0, _pos, "episode length, s (2000 steps of 50 ms)")
    control_period: float = param(0.05, _pos, "controller period, s (hardware: 0.09)")
    physics_dt: float = param(0.01, _pos, "physics step, s; divides control_period")
    max_speed: float = param(0.5, _pos, "forward speed with both outputs at 1, m/s")
    track_width: float = param(0.1, _pos, "distance between the wheels, m")
    layout_index: int = param(0, Interval(int, 0, None), "which of the run's fixed layouts")

    @property
    def n_inputs(self) -> int:
        """Sensor inputs: angle, R, G, B, then one tactile unit per landmark sensed."""
        return 4 + self.tactile_units

    # counts the compiled kernels read, each bounded: a run of 1e308 s has no step count
    derived = (
        _ratio_count("steps per episode", "lifetime", "control_period", MAX_STEPS),
        _ratio_count("substeps per control step", "control_period", "physics_dt", MAX_SUBSTEPS),
    )

    @property
    def steps(self) -> int:
        return int(round(self.lifetime / self.control_period))

    @property
    def substeps(self) -> int:
        return int(round(self.control_period / self.physics_dt))

    def _check_fields(self) -> None:
        if self.max_distance < self.min_distance:
            self._fail("max_distance", self.max_distance, f">= min_distance ({self.min_distance})")
        room = self.arena_size - self.landmark_size
        if self.min_distance > room:
            self._fail(
                "min_distance",
                self.min_distance,
                f"<= arena_size - landmark_size ({room:g} m): room for the placement rule",
            )
        if 2 * self.reach_radius >= self.min_distance:
            self._fail("reach_radius", self.reach_radius, "< min_distance / 2 (disjoint landmarks)")
        ratio = self.control_period / self.physics_dt
        whole_ratio = not math.isfinite(ratio) or abs(ratio - round(ratio)) <= 1e-6 * ratio
        if ratio < 1 - 1e-9 or not whole_ratio:  # an infinite one: the substeps' bound
            self._fail(
                "physics_dt",
                self.physics_dt,
                f"control_period ({self.control_period} s) / a whole number >= 1",
            )


DESCRIPTORS = ("nest_alternation", "in_order_visits", "memory_information", "swap_first_visit")


@dataclass(frozen=True)
class BehaviourParams(Params):
    """The ``[behaviour]`` table: what a quality-diversity search's archive is a map of."""

    descriptors: tuple = param(
        ("nest_alternation", "in_order_visits"),
        ListOf(Options(DESCRIPTORS), min_length=1),
        "behaviour descriptors, in axis order (ForagingProblem.evaluate_descriptors)",
    )

    def _check_fields(self) -> None:
        names = list(self.descriptors)
        for i, name in enumerate(names):
            if name in names[:i]:
                self._fail("descriptors", names, "each descriptor once")


def place_landmarks(p: ForagingParams, rng: np.random.Generator) -> np.ndarray:
    """(3, 2) food, water, nest centres: uniform in the arena (each square inside it) with
    every pairwise distance in [min_distance, max_distance] (sec. 3.1), by rejection."""
    lo, hi = p.landmark_size / 2, p.arena_size - p.landmark_size / 2
    for _ in range(100):
        pts = rng.uniform(lo, hi, size=(10_000, 3, 2))
        d = np.linalg.norm(pts[:, [0, 0, 1]] - pts[:, [1, 2, 2]], axis=2)
        ok = np.all((d >= p.min_distance) & (d <= p.max_distance), axis=1)
        if ok.any():
            return pts[int(np.argmax(ok))]
    raise ConfigError(
        f"world.min_distance: got {p.min_distance}; allowed: a placement rule that random "
        f"placement can meet in a {p.arena_size} m arena (none found in 1e6 tries)"
    )


def _relocate(p: ForagingParams, base: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """New food and water positions that keep the nest and the distance rule."""
    for _ in range(100):
        new = place_landmarks(p, rng)
        new = new - new[NEST] + base[NEST]  # translate so the nest stays put
        inside = np.all((new >= p.landmark_size / 2) & (new <= p.arena_size - p.landmark_size / 2))
        if inside:
            return new
    raise ConfigError("world.change: got 'relocate'; allowed: an arena with room to relocate")


def make_world(world: ForagingParams, seed: int = 0, *,
               swaps: int = 0) -> tuple[np.ndarray, WorldConsts]:  # fmt: skip
    """The landmark phases ``(3, 3, 2)`` (before T/3, to 2T/3, after) of run ``seed``'s
    layout ``world.layout_index``, and the kernel's constants: what every driver of the
    compiled world (rollout, ``world_step``) reads. With ``swaps`` (changing environment;
    training episodes, ``[training] swaps``) the first two phases alternate instead, changing
    ``swaps`` times, evenly spaced (``brain_rollout.layout_phase``)."""
    rng = np.random.default_rng(world_seed(seed, world.layout_index))
    base = place_landmarks(world, rng)
    second = base[[WATER, FOOD, NEST]] if world.change == "swap" else _relocate(world, base, rng)
    if world.environment == "fixed":
        second = base
    landmarks = np.ascontiguousarray(np.stack([base, second, base]))  # (3, 3, 2)
    T = world.steps
    changing = world.environment == "changing"
    half = math.radians(world.view_angle) / 2
    consts = WorldConsts(
        arena=world.arena_size, reach2=world.reach_radius**2, cos2_half=math.cos(half) ** 2,
        inv_view=1.0 / math.radians(world.view_angle), noise_sd=world.angle_noise,
        max_speed=world.max_speed, track=world.track_width, dt=world.physics_dt,
        substeps=world.substeps, steps=T,
        t_change1=T // 3 if changing else T + 1, t_change2=(2 * T) // 3 if changing else T + 1,
        n_tactile=world.tactile_units, nest_reward=1.0 if world.nest_reward else 0.0,
        start=0 if world.sequence_start == "food" else 3, policy=0,
        swaps=swaps if changing else 0,
    )  # fmt: skip
    return landmarks, consts


class ForagingProblem:
    """Cyber Rodent foraging: visit food, nest, water, nest, ... in order.

    ## Description
    A two-wheeled robot in a 5 m x 5 m arena with three 0.05 m square landmarks, food (red),
    water (blue) and nest (green), placed at random with pairwise distances 1.8-2.3 m. It
    must visit them in the cyclic order F, N, W, N (Capi & Doya 2005, sec. 3.1). The layout
    is fixed for a whole run (drawn from ``seeding.world_seed(run_seed, layout_index)``).

    ## Observations (7 inputs; 6 with ``tactile_units = 2``)
    | index | name    | min | max | meaning                                                    |
    |-------|---------|-----|-----|------------------------------------------------------------|
    | 0     | angle   | 0   | 1   | nearest landmark in view: 0 = 45 deg right, 1 = 45 deg left;|
    |       |         |     |     | + N(0, angle_noise), clipped; 0 when none is in view      |
    | 1-3   | R, G, B | 0   | 1   | its colour (food R, nest G, water B); 0 when none in view  |
    | 4     | T_food  | 0   | 1   | 1 while on the food reached in order                       |
    | 5     | T_water | 0   | 1   | 1 while on the water reached in order                      |
    | 6     | T_nest  | 0   | 1   | 1 while on the nest reached in order (3 tactile units only)|

    ## Actions
    Two sigmoid outputs (left, right) in [0, 1]: wheel speeds ``max_speed * y`` (eq. 4);
    differential drive with ``track_width``; walls stop the robot (position clipped).

    ## Rewards
    Entering a landmark's ``reach_radius``: +1 if it is the next in the sequence (which
    then advances), -1 otherwise (the sequence stays). With ``nest_reward = false`` nest
    visits give 0 but still advance the sequence. Fitness = the sum over the episode.

    ## Start
    Uniform random position in the arena and heading in [0, 2 pi) from the episode seed;
    the first goal is ``sequence_start``; starting inside a landmark is not a visit.

    ## End
    After ``lifetime`` s (2000 control steps of 50 ms); nothing ends an episode early.
    With ``environment = "changing"`` food and water swap (or relocate) at step T/3 and
    change back at 2T/3.

    ## Behaviour descriptors (quality-diversity searches)
    ``evaluate_descriptors`` gives the ``descriptors`` named, each in [0, 1], pooled over a
    genome's episodes: ``nest_alternation`` (alternating nest departures / departures after
    the first), ``in_order_visits`` (per episode / ``DESCRIPTOR_VISITS``, clipped) and
    ``memory_information`` (what the memory units' states tell of the goal:
    :func:`memory_information`; for a brain without memory units, what its hidden units'
    states tell, read the same way, :attr:`state_units`) and ``swap_first_visit`` (of the
    changes of layout while the goal is food or water, the share whose first visit
    afterwards is the goal: :func:`swap_first_visit`; 0 without such a change).

    ## Arguments
    ``ForagingProblem(world: ForagingParams, brain: BrainParams, seed=0, block_size=128,
    descriptors=("nest_alternation", "in_order_visits"), training_swaps=0,
    training_exchange=0.0, training_swap_share=1.0)``; with
    ``training_swaps`` > 0 (changing environment) the problem is a search's training world,
    food and water swapping that many times an episode (``TrainingParams``); with
    ``training_exchange`` > 0, that share of its episodes (by seed,
    ``training.exchanged_episodes``) has food and water in each other's place
    throughout; with ``training_swap_share`` < 1 only that share (``swap_world_episodes``)
    has the swaps, the others the test world's two changes. Both apply to evaluations
    (fitness, visits, descriptors); traces and the scripted policies show the run's layout.
    """

    def __init__(self, world: ForagingParams, brain: BrainParams, seed: int = 0, *,
                 block_size: int = 128, descriptors: tuple = BehaviourParams.descriptors,
                 training_swaps: int = 0, training_exchange: float = 0.0,
                 training_swap_share: float = 1.0) -> None:  # fmt: skip
        self.descriptor_names = BehaviourParams(descriptors=tuple(descriptors)).descriptors
        self.world, self.brain_params, self.seed = world, brain, seed
        self.brain = BRAINS[brain.name]
        self.n_inputs, self.n_outputs = world.n_inputs, 2
        self.layout = self.brain.layout(
            self.n_inputs, 2, max_hidden=brain.max_hidden, max_memory=brain.max_memory
        )
        M = brain.max_memory if self.brain.USES_MEMORY else 1
        self.packing = Packing(self.n_inputs, 2, brain.max_hidden, M)
        self.block_size = int(block_size)
        self.landmarks, self.consts = make_world(world, seed, swaps=training_swaps)
        self.exchange = float(training_exchange)
        self.swap_share = float(training_swap_share) if self.consts.swaps else 1.0
        # the episodes outside the swap share are the test world's (two changes)
        self._plain_consts = make_world(world, seed)[1] if self.swap_share < 1 else self.consts
        self._exchanged = exchange_food_water(self.landmarks)

    # -- evaluation --------------------------------------------------------------------
    def _run(self, packed: np.ndarray, seeds: np.ndarray, policy: str, rec: bool,
             actions: np.ndarray | None = None,
             stats: np.ndarray | None = None,
             landmarks: np.ndarray | None = None,
             consts: WorldConsts | None = None) -> tuple:  # fmt: skip
        if policy not in POLICIES:
            raise ValueError(f"policy: got {policy!r}; allowed: {', '.join(POLICIES)}")
        c = (self.consts if consts is None else consts)._replace(policy=POLICIES[policy])
        R, T, pk = packed.shape[0], c.steps, self.packing
        width = 3 + pk.n_in + pk.H + pk.M + pk.n_out + 1
        tr_f = np.zeros((R, T, width) if rec else (0, 0, 0))
        tr_i = np.zeros((R, T, 2) if rec else (0, 0, 0), dtype=np.int64)
        acts = np.zeros((0, 0, 2))
        if policy == "replay":
            acts = np.ascontiguousarray(actions, dtype=np.float64)
            if acts.shape != (R, T, 2) or not np.all(np.isfinite(acts)):
                raise ValueError(
                    f"actions: got shape {np.shape(actions)}; allowed: finite ({R}, {T}, 2) "
                    "wheel outputs, one row of T steps per seed"
                )
        elif actions is not None:
            raise ValueError(f"actions: given with policy {policy!r}; allowed: only 'replay'")
        dims = (pk.n_in, pk.n_out, pk.H, pk.M)
        lm = self.landmarks if landmarks is None else landmarks
        fit = rollout(
            np.ascontiguousarray(packed), np.ascontiguousarray(seeds, dtype=np.uint64),
            lm, c, pk.offsets, dims, self.brain.USES_CONTEXT, self.brain.USES_MEMORY,
            self.block_size, rec, tr_f, tr_i, acts, stats,
        )  # fmt: skip
        return fit, tr_f, tr_i

    def _seeds(self, seeds: object, n: int) -> np.ndarray:
        s = np.asarray(seeds)
        if s.ndim == 1:
            s = s[:, None]
        if s.ndim != 2 or s.shape[0] != n or s.shape[1] < 1:
            raise ValueError(f"seeds: got shape {np.shape(seeds)}; allowed: ({n}, K) uint64")
        return s.astype(np.uint64)

    def evaluate(self, genomes: np.ndarray, seeds: np.ndarray) -> np.ndarray:
        """(N, K) fitness of N genomes, each over K episodes seeded by ``seeds`` (N, K)."""
        fit, _ = self._rollout_counts(genomes, seeds, counted=False)
        return fit

    def evaluate_visits(self, genomes: np.ndarray, seeds: np.ndarray, *,
                        memory: bool = False) -> tuple:  # fmt: skip
        """Fitness (N, K) and visit counts (N, K, 6) int64 of N genomes over K episodes:
        [in order, out of order, nest departures after the first, those that alternate,
        changes of layout while the goal is food or water, those whose first visit after
        is the goal]
        (``brain_rollout.visit_stats``). The counts come from the same compiled rollout
        as :meth:`evaluate`, at its speed, for searches that use behaviour descriptors.
        With ``memory``, the counts have ``6 + 4 * 2**S`` columns (S = :attr:`state_units`:
        the memory units, or the hidden units of a brain without them): then the control
        steps per (state pattern, goal) pair (``brain_rollout.memory_goal_stats``; see
        :func:`memory_information`)."""
        return self._rollout_counts(genomes, seeds, counted=True, memory=memory)

    def _rollout_counts(self, genomes: np.ndarray, seeds: np.ndarray, *, counted: bool,
                        memory: bool = False) -> tuple:  # fmt: skip
        """(N, K) fitness and, when ``counted``, (N, K, C) visit counts (else None)."""
        g = check_genomes(genomes, self.layout)
        s = self._seeds(seeds, g.shape[0])
        N, K = s.shape
        packed = np.repeat(self.brain.pack(g, self.layout, self.packing), K, axis=0)
        C = N_VISIT_STATS + (4 << self.state_units if memory else 0)
        counts = np.zeros((N * K, C), np.int64) if counted else None
        flat = s.reshape(-1)
        fit = np.empty(N * K)
        for rows, lm, consts in self._layout_groups(flat):
            part = None if counts is None else counts[rows]
            fit[rows], _, _ = self._run(packed[rows], flat[rows], "brain", False,
                                        stats=part, landmarks=lm, consts=consts)  # fmt: skip
            if counts is not None:
                counts[rows] = part
        return fit.reshape(N, K), None if counts is None else counts.reshape(N, K, C)

    def _layout_groups(self, seeds: np.ndarray) -> list[tuple[Any, np.ndarray, WorldConsts]]:
        """(rows, landmark phases, constants) of one kernel call each: every episode in the
        run's layout and world (rows a slice, so no copies), or, with exchanged training
        episodes or a swap share below 1, each combination apart: the same kernel, up to two
        layouts and two worlds."""
        exchanged = exchanged_episodes(seeds, self.exchange)
        in_swaps = swap_world_episodes(seeds, self.swap_share)
        if not exchanged.any() and in_swaps.all():
            return [(slice(None), self.landmarks, self.consts)]
        groups = []
        for ex, lm in ((False, self.landmarks), (True, self._exchanged)):
            for sw, consts in ((True, self.consts), (False, self._plain_consts)):
                rows = (exchanged == ex) & (in_swaps == sw)
                if rows.any():
                    groups.append((rows, lm, consts))
        return groups

    @property
    def state_units(self) -> int:
        """The units whose on/off pattern ``memory=True`` counts against the goal: the memory
        units of a brain that has them (LRNN), else the hidden units (an Elman network keeps
        its state there; a feed-forward one has only what it sees)."""
        return self.packing.M if self.brain.USES_MEMORY else self.packing.H

    def evaluate_descriptors(self, genomes: np.ndarray, seeds: np.ndarray) -> tuple:
        """Fitness (N, K) and behaviour descriptors (N, D) in [0, 1], pooled over the K
        episodes, for quality-diversity searches: ``descriptor_names`` in order (by
        default the nest alternation, 0 with no departures, and the in-order visits per
        episode / ``DESCRIPTOR_VISITS``, clipped). The F-N-W-N sequence is alternation 1 at
        many visits; a reactive loop, alternation 0."""
        memory = "memory_information" in self.descriptor_names
        fit, counts = self.evaluate_visits(genomes, seeds, memory=memory)
        c = counts.sum(axis=1)
        cols = [descriptor(name, c, fit.shape[1]) for name in self.descriptor_names]
        return fit, np.stack(cols, axis=1)

    def evaluate_policy(self, policy: str, seeds: np.ndarray, *,
                        actions: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
        """Fitness (R,) of the ``"scripted"`` (knows the sequence and the landmark
        positions: an upper bound), ``"idle"`` (never moves) or ``"replay"`` policy (the
        wheel outputs ``actions`` (R, T, 2), given in advance, clipped to [0, 1])."""
        s = np.asarray(seeds, dtype=np.uint64).reshape(-1)
        return self._run(np.zeros((s.size, self.packing.size)), s, policy, False, actions)[0]

    # -- traces --------------------------------------------------------------------------
    def trace_batch(self, genomes: np.ndarray | None, seeds: np.ndarray, *, policy: str = "brain",
                    actions: np.ndarray | None = None) -> dict[str, Any]:  # fmt: skip
        """Traces of R rows (genome r with seed r), arrays with a leading R axis; ``actions``
        (R, T, 2) for ``policy="replay"``."""
        s = np.asarray(seeds, dtype=np.uint64).reshape(-1)
        if policy == "brain":
            g = check_genomes(genomes, self.layout)
            if g.shape[0] != s.size:
                raise ValueError(f"seeds: got {s.size}; allowed: one per genome ({g.shape[0]})")
            packed = self.brain.pack(g, self.layout, self.packing)
        else:
            packed = np.zeros((s.size, self.packing.size))
        fit, tf, ti = self._run(packed, s, policy, True, actions)
        pk, T = self.packing, self.consts.steps
        cut = np.cumsum([3, pk.n_in, pk.H, pk.M, pk.n_out])
        c = self.consts
        steps = np.arange(T)
        phase = ((steps * (c.swaps + 1) // T) % 2 if c.swaps > 0
                 else (steps >= c.t_change1).astype(int) + (steps >= c.t_change2))  # fmt: skip
        return {
            "fitness": fit,
            "t": np.arange(T) * self.world.control_period,
            "pose": tf[:, :, : cut[0]],
            "inputs": tf[:, :, cut[0] : cut[1]],
            "hidden": tf[:, :, cut[1] : cut[2]],
            "memory": tf[:, :, cut[2] : cut[3]],
            "outputs": tf[:, :, cut[3] : cut[4]],
            "reward": tf[:, :, -1],
            "goal": ti[:, :, 0],
            "visit": ti[:, :, 1],
            "landmarks": self.landmarks[phase],
        }

    def trace(self, genome: np.ndarray | None, seed: int, *,
              policy: str = "brain") -> dict[str, Any]:  # fmt: skip
        """One episode's trace; see docs: pose (T, 3) x, y, heading; inputs (T, n_in);
        hidden (T, n_hidden); memory (T, n_memory); outputs (T, 2); reward, goal, visit
        (T,); landmarks (T, 3, 2); t (T,); fitness (float)."""
        return self.traces(genome, [seed], policy=policy)[0]

    def traces(self, genome: np.ndarray | None, seeds: Any, *,
               policy: str = "brain") -> list[dict[str, Any]]:  # fmt: skip
        """:meth:`trace` of one genome on each of ``seeds``, from one batched rollout (a
        rollout of one agent costs nearly what a vector of them does)."""
        s = np.asarray(seeds, dtype=np.uint64).reshape(-1)
        g = None if genome is None else np.repeat(np.atleast_2d(genome), s.size, axis=0)
        tb = self.trace_batch(g, s, policy=policy)
        d = self.brain.decode(genome, self.layout) if policy == "brain" else None
        out = []
        for r in range(s.size):
            tr = {k: (v[r] if k not in ("t", "landmarks") else v) for k, v in tb.items()}
            tr["fitness"] = float(tr["fitness"])
            if d is not None:
                tr["hidden"] = tr["hidden"][:, : d["n_hidden"]]
                tr["memory"] = tr["memory"][:, : d["n_memory"]]
            tr["landmark_names"] = list(LANDMARKS)
            out.append(tr)
        return out

    def reference_trace(self, genome: np.ndarray | None, seed: int, *,
                        policy: str = "brain") -> dict[str, Any]:  # fmt: skip
        """The same episode by the pure-Python reference (slow; for tests)."""
        net = None
        if policy == "brain":
            g = check_genomes(genome, self.layout)[0]
            net = self.brain.decode(g, self.layout)
        c = self.consts._replace(policy=POLICIES[policy])
        return reference.episode(net, int(seed), self.landmarks, c)

    def describe(self, genome: np.ndarray) -> dict[str, Any]:
        """JSON-able phenotype: brain name, unit counts, weight matrices as lists."""
        g = check_genomes(genome, self.layout)[0]
        d = self.brain.decode(g, self.layout)
        out = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in d.items()}
        out["inputs"] = ["angle", "R", "G", "B", "T_food", "T_water", "T_nest"][: self.n_inputs]
        out["outputs"] = ["left", "right"]
        out["landmarks"] = {n: self.landmarks[0, i].tolist() for i, n in enumerate(LANDMARKS)}
        return out

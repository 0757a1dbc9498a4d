"""Capacity certificates: built genomes that show what each Capi & Doya brain can do.

A negative verdict ("the GA's LRNN does not follow F-N-W-N") means something only next to what
the brain can represent (docs/architecture.md, invariant 8). The LRNN's and GRNN's builders
write, gene by gene in the paper's layouts (Fig. 2), controllers whose logic can be read off
their weights; the FFNN's is readable rules fitted into its weights (below). Every gene stays
inside its bounds, so any search over the same layout could find them.

The inputs are ``angle, R, G, B, T_food, T_water, T_nest`` (``ForagingProblem``); the
network has no biases (eq. 1-3), and sigmoid(0) = 0.5 is the only free constant.

**LRNN** (147 genes): four memory units and five hidden units.

* ``bias1``, ``bias2``: memory units with no inputs, unconnected, threshold 0: sigmoid(x) >= 0
  always holds, so they are always 1 and serve as the biases eq. 2 lacks (two, because one
  weight cannot exceed 10 and a three-way conjunction needs -15).
* ``to_nest``: a flip-flop set by ``T_food`` or ``T_water`` (an in-order food or water
  visit), reset by ``T_nest``, held by its self weight (5 keeps sigmoid >= 0.7 = threshold,
  no input gives 0.5 < 0.7, so it stays off).
* ``last_food``: set by ``T_food``, reset by ``T_water``: which way to leave the nest, the
  task's non-Markovian bit.
* The goal is then nest (``to_nest``), water (``last_food`` and not ``to_nest``) or food.
  Hidden units 0-2 fire when the colour in view is the goal's (G and nest, B and water, R and
  food): each a conjunction of 10-weights against a -15 or -5 bias. Hidden 3 reads the angle
  (sigmoid(10 angle - 5): 0.5 dead ahead); hidden 4 is a constant 1.
* Outputs: the constant drives a saturated pivot (left wheel on, right off) that the angle
  cannot reverse; a matched goal brings both wheels into their linear range, where the
  angle steers toward it. These are the six ``MotorGains``.

**LRNN with 2 tactile units** (137 genes; end of sec. 4.2: no ``T_nest``, no nest reward).
Nothing signals the nest visit, but its sight does: the robot steers at the nest until it
crosses it, and then the nest leaves the view behind it (the paper's LRNN "utilized the
visibility of nest position"). A fifth memory unit, ``seen_nest``, is set by G, held, and
reset by ``T_food`` or ``T_water``; ``to_nest`` is reset when the nest was seen and is no
longer in view: its input G +4, self 7, lateral ``seen_nest`` -3 against threshold
sigmoid(5) (on while heading to an unseen nest, 7, or to one in view, 8; off once it is
lost, 4; G alone cannot set it, 4 < 5; a tactile pulse, +10, sets it whatever the rest).
The hidden and output layers are the 7-input construction's. A nest lost from view before
it is reached (another landmark nearer in the view) ends the nest phase early: a cost of
using sight for touch. There the FFNN's rules (below) lose their nest step with ``T_nest``'s
row, and the GRNN has no construction of its own (its five units are all taken by the
3-tactile one, and its flip-flop's hold, self 10 against the constant's -5, leaves too
little margin for a reset on the nest's sight): it keeps the FFNN's, embedded.

**GRNN** (76 genes): no biases and no binary units, so a constant hidden unit (self context
weight 10 on an initial context of 1) stands in for the bias, and two flip-flops against it
hold ``last_food`` and ``to_nest``. Matching the colour in view to the goal takes three
conjunctions that no single unit computes (one-hot colour against one-hot goal is XOR-like)
and only two units are left, so the match is split over the context (one unit reads
another's previous value) and the output sigmoids; with no unit left for the angle, the
robot pivots one way while searching, a direction set by the state (sec. 4.1's "turn a
particular way", made a function of the state), and steers only through the saturating
match units. :func:`grnn_certificate` gives the unit-by-unit reasoning.

**FFNN** (46 genes): no unit holds anything from one step to the next, yet the robot's pose
does: :mod:`.pose_memory` writes seven memoryless rules under which the side the robot keeps
the nest on, set by a pivot on the food or the water, carries "came from food" to the nest
and out of it toward the water (sec. 4.1's FFNN that "uses the layout and its heading"). The
genome is those rules distilled into the network (``pose_memory.distil``, behavioural
cloning with DAgger on layout 0's tuning episodes), weights below; a layout of the other
handedness gets its exact mirror image (``pose_memory.mirror_weights``), so the builder
reads the layout (:func:`certificate_for`). It follows the sequence in the fixed world; in
the changing one, where the swap reverses the layout's handedness for a third of the episode,
it does not (fitness 7.7, nest alternation 0.6: a lower bound of the FFNN there, which
searches pass).

The scores the report shows are measured (:func:`.levels.measure_levels`); the thresholds
the tests hold them to are in ``tests/test_certificates.py``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import astuple, dataclass

import numpy as np

from ...brains import ffnn, grnn, lrnn
from .pose_memory import handedness, mirror_weights

__all__ = [
    "MotorGains",
    "lrnn_certificate",
    "grnn_certificate",
    "ffnn_certificate",
    "certificate_for",
    "certificates_for",
    "embed_ffnn",
    "tune_gains",
    "CERTIFICATES",
]

LEFT, RIGHT = 0, 1  # outputs (wheels)
G_CONST, G_LAST_FOOD, G_TO_NEST, NEST_OR_WATER, FOOD_WATER = 0, 1, 2, 3, 4  # GRNN hidden
X = {"angle": 0, "R": 1, "G": 2, "B": 3, "T_food": 4, "T_water": 5, "T_nest": 6}
BIAS1, BIAS2, TO_NEST, LAST_FOOD, SEEN_NEST = 0, 1, 2, 3, 4  # LRNN memory units
NEST_MATCH, WATER_MATCH, FOOD_MATCH, ANGLE, CONST = 0, 1, 2, 3, 4  # LRNN hidden units


@dataclass(frozen=True)
class MotorGains:
    """Hidden -> output weights: ``match`` (each colour-match unit), ``angle``, ``const``
    for the left and the right wheel. The defaults keep the pivot saturated whatever the
    angle (const_l + const_r > 2 |angle|) and drive straight at a centred goal."""

    match_l: float = -2.0
    angle_l: float = -6.0
    const_l: float = 7.0
    match_r: float = 6.0
    angle_r: float = 6.0
    const_r: float = -7.0


def _set(lay: object, g: np.ndarray, name: str, index: tuple, value: float) -> None:
    seg = lay.segment(name)
    flat = np.ravel_multi_index(index, seg.shape)
    g[lay.slice(name).start + flat] = value


def lrnn_certificate(n_inputs: int = 7, gains: MotorGains | None = None) -> np.ndarray:
    """The LRNN genome of the module docstring: 147 genes for 7 inputs, 137 for 6 (2 tactile
    units: ``to_nest`` reset by the nest's sight, one more memory unit)."""
    if n_inputs not in (6, 7):
        raise ValueError(f"n_inputs: got {n_inputs}; allowed: 7 (3 tactile units), 6 (2)")
    k = gains or MotorGains()
    lay = lrnn.layout(n_inputs, 2)
    g = np.zeros(lay.size)
    g[lay.slice("mem_lateral")] = 0.0  # no inhibition: the flip-flops are independent
    for unit in (BIAS1, BIAS2):  # thresh 0, no inputs, unconnected: always 1
        _set(lay, g, "thresh", (unit,), 0.0)
        _set(lay, g, "connect", (unit,), 0.0)
    nest_off = ("T_nest",) if n_inputs == 7 else ()
    for unit, on, off in ((TO_NEST, ("T_food", "T_water"), nest_off),
                          (LAST_FOOD, ("T_food",), ("T_water",))):  # fmt: skip
        for name in on:
            _set(lay, g, "w_im", (X[name], unit), 10.0)
        for name in off:
            _set(lay, g, "w_im", (X[name], unit), -10.0)
        _set(lay, g, "mem_self", (unit,), 5.0)
        _set(lay, g, "thresh", (unit,), 0.7)
        _set(lay, g, "connect", (unit,), 1.0)
        _set(lay, g, "m0", (unit,), 0.0)
    if n_inputs == 6:
        _nest_by_sight(lay, g)
    # colour-match units: 10 colour + 10 per condition against the bias units
    w_mh = {
        NEST_MATCH: {TO_NEST: 10.0, BIAS1: -10.0, BIAS2: -5.0},
        WATER_MATCH: {LAST_FOOD: 10.0, TO_NEST: -10.0, BIAS1: -10.0, BIAS2: -5.0},
        FOOD_MATCH: {LAST_FOOD: -10.0, TO_NEST: -10.0, BIAS2: -5.0},
        ANGLE: {BIAS2: -5.0},
        CONST: {BIAS1: 10.0},
    }
    for h, row in w_mh.items():
        for m, w in row.items():
            _set(lay, g, "w_mh", (m, h), w)
    for h, colour in ((NEST_MATCH, "G"), (WATER_MATCH, "B"), (FOOD_MATCH, "R")):
        _set(lay, g, "w_ih", (X[colour], h), 10.0)
    _set(lay, g, "w_ih", (X["angle"], ANGLE), 10.0)
    for h in (NEST_MATCH, WATER_MATCH, FOOD_MATCH):
        _set(lay, g, "w_ho", (h, 0), k.match_l)
        _set(lay, g, "w_ho", (h, 1), k.match_r)
    _set(lay, g, "w_ho", (ANGLE, 0), k.angle_l)
    _set(lay, g, "w_ho", (ANGLE, 1), k.angle_r)
    _set(lay, g, "w_ho", (CONST, 0), k.const_l)
    _set(lay, g, "w_ho", (CONST, 1), k.const_r)
    g[lay.slice("n_hidden")] = 4.5  # ceil -> 5
    g[lay.slice("n_memory")] = 3.5 if n_inputs == 7 else 4.5  # ceil -> 4 or 5
    return np.clip(g, lay.low, lay.high)


def _nest_by_sight(lay: object, g: np.ndarray) -> None:
    """2 tactile units: ``seen_nest`` set by G, held, reset by a food or water pulse;
    ``to_nest`` off once the nest has been seen and is out of view (module docstring)."""
    for name, w in (("G", 5.0), ("T_food", -10.0), ("T_water", -10.0)):
        _set(lay, g, "w_im", (X[name], SEEN_NEST), w)
    _set(lay, g, "mem_self", (SEEN_NEST,), 5.0)
    _set(lay, g, "thresh", (SEEN_NEST,), 1.0 / (1.0 + np.exp(-2.0)))  # on at a sum >= 2
    _set(lay, g, "connect", (SEEN_NEST,), 1.0)
    _set(lay, g, "m0", (SEEN_NEST,), 0.0)
    _set(lay, g, "w_im", (X["G"], TO_NEST), 4.0)
    _set(lay, g, "mem_self", (TO_NEST,), 7.0)
    _set(lay, g, "thresh", (TO_NEST,), 1.0 / (1.0 + np.exp(-5.0)))  # on at a sum >= 5
    pairs = [tuple(p) for p in lrnn.lateral_pairs(lay.segment("mem_self").shape[0])]
    g[lay.slice("mem_lateral").start + pairs.index((SEEN_NEST, TO_NEST))] = -3.0


def grnn_certificate(n_inputs: int = 7) -> np.ndarray:
    """The GRNN genome (76 genes): three state units, two colour-match units and a
    phase-dependent pivot.

    The network has no biases and no binary units (h_t = sigmoid(W_ih' x_t + W_ch' h_{t-1}),
    y = sigmoid(W_ho' h_t)). Each weight below is (from -> to). Flip-flop values are
    ~0.993 (on) and ~0.007 (off).

    State (three units; the context weights make them memories):

    * ``G_CONST`` (0): self weight 10, initial context 1: stays at sigmoid(10) ~ 1. It stands
      in for the bias the network lacks.
    * ``G_LAST_FOOD`` a (1): flip-flop, +10 ``T_food`` (set), -10 ``T_water`` (reset), self +10,
      ``G_CONST`` -5. Held states are sigmoid(+-5), and one tactile pulse overrides the hold
      (+-10 > 5). Initial context 0. It says which way to leave the nest.
    * ``G_TO_NEST`` b (2): the same flip-flop, set by ``T_food`` or ``T_water``, reset by
      ``T_nest``. Together, a and b give the goal: nest if b, otherwise water if a, food if not.

    Matching the goal colour takes three colour-and-state conjunctions. No single sigmoid
    unit can compute them (a one-hot colour matched to a one-hot goal is XOR-like), and only
    two units are left. So the job is split by phase, and two more "layers" are used: the
    context (a unit reads another's value from the previous step) and the output sigmoids.

    * ``NEST_OR_WATER`` v (3): G +10, R -10, B +3.3, a +3.4, b -3.4, ``G_CONST`` -4.1, angle
      -0.8 (a small tilt toward landmarks on the right). When b is on (goal nest) it fires
      (~0.85-0.99) only for G. When b is off it fires for B when a is on ("water seen while
      water is the goal"), which is a helper for u, and also for G (don't-care: u vetoes G).
      A linear programme on the 16 (colour x a x b) cases puts the widest possible margin
      at 1.67 logits for these weights (bounded by 10).
    * ``FOOD_WATER`` u (4): the match when b is off. R +10, G -10, B +5, a -3.5, b -10,
      ``G_CONST`` -9.4, v (context) +10, angle +3. It is on for (R, not a) and for (B, a, via
      v from the previous step) and off otherwise: the XOR is split over v -> u. b -10
      switches it off while the goal is the nest. The angle weight (+3, on top of a margin
      of ~1.7) makes u, and so the right wheel, stronger when the matched landmark is to
      the left, and weaker when it is to the right: the only proportional steering.

    Outputs (sec. 4.1's "turn a particular way", made a function of the state). While the
    goal is not in view the robot pivots, one wheel on and the other off: right (clockwise)
    while b is off, left while b is on. The goal colour switches the stopped wheel on:

    * left wheel: ``G_CONST`` +4.2, a +3.6, b -10, v +9.5, u +1. With b off it is always on
      (4.2 or more). With b on it is on only when v sees G, so it is the nest gate. a +3.6
      gives the left wheel a little forward speed in the nest search after food.
    * right wheel: ``G_CONST`` -5, b +10, u +9.3, v +5.6. With b on it is always on. With b
      off it is on for a food or water match (u). v +5.6 adds a gentle forward curve when
      the nest is in view on the way to food or water, and a margin for the water match.

    The motor weights (the ten output weights and the angle and ``G_CONST`` weights of u and
    v) were tuned from a hand-set start by a (1+1) search on episodes of run seeds 11-15
    (``seeding.episode_seeds(s, 5, ...)``), not on the test episodes, then rounded. The
    hand-set start (the same logic, with a flat pivot/straight motor layer) scored ~9 fixed
    and ~7 changing. The logic weights are the linear programme's.

    Limits: there is no spare unit for the angle, so the robot steers only through the
    saturating match units. It tracks a goal seen on the side it pivots toward, but a goal
    seen on the other side drifts out of view and costs a near full turn. Pivoting next to
    a landmark it has just visited can re-enter it, a wrong visit (mostly the nest). The
    1.7-logit margins leave the match units at 0.85 rather than 0.99.
    """
    lay = grnn.layout(n_inputs, 2)
    g = np.zeros(lay.size)
    _set(lay, g, "w_ch", (G_CONST, G_CONST), 10.0)
    _set(lay, g, "h0", (G_CONST,), 1.0)
    for unit, on, off in ((G_LAST_FOOD, ("T_food",), ("T_water",)),
                          (G_TO_NEST, ("T_food", "T_water"), ("T_nest",))):  # fmt: skip
        for name in on:
            _set(lay, g, "w_ih", (X[name], unit), 10.0)
        for name in off:
            _set(lay, g, "w_ih", (X[name], unit), -10.0)
        _set(lay, g, "w_ch", (unit, unit), 10.0)
        _set(lay, g, "w_ch", (G_CONST, unit), -5.0)
        _set(lay, g, "h0", (unit,), 0.0)
    v, u = NEST_OR_WATER, FOOD_WATER
    for name, w in (("R", -10.0), ("G", 10.0), ("B", 3.3), ("angle", -0.8)):
        _set(lay, g, "w_ih", (X[name], v), w)
    for unit, w in ((G_LAST_FOOD, 3.4), (G_TO_NEST, -3.4), (G_CONST, -4.1)):
        _set(lay, g, "w_ch", (unit, v), w)
    for name, w in (("R", 10.0), ("G", -10.0), ("B", 5.0), ("angle", 3.0)):
        _set(lay, g, "w_ih", (X[name], u), w)
    for unit, w in ((G_LAST_FOOD, -3.5), (G_TO_NEST, -10.0), (G_CONST, -9.4), (v, 10.0)):
        _set(lay, g, "w_ch", (unit, u), w)
    for unit, w in ((G_CONST, 4.2), (G_LAST_FOOD, 3.6), (G_TO_NEST, -10.0), (v, 9.5), (u, 1.0)):
        _set(lay, g, "w_ho", (unit, LEFT), w)
    for unit, w in ((G_CONST, -5.0), (G_TO_NEST, 10.0), (v, 5.6), (u, 9.3)):
        _set(lay, g, "w_ho", (unit, RIGHT), w)
    g[lay.slice("n_hidden")] = 4.5  # ceil -> 5
    return np.clip(g, lay.low, lay.high)


def tune_gains(
    score: Callable[[np.ndarray], np.ndarray],
    rng: np.random.Generator,
    *,
    iterations: int = 25,
    population: int = 12,
    sigma: float = 3.0,
    n_inputs: int = 7,
) -> tuple[MotorGains, float]:
    """The LRNN certificate's six :class:`MotorGains` tuned for one layout, and their score.

    ``score`` maps genomes (N, 147; 137 with ``n_inputs`` 6) to their mean fitness (N,) on
    the tuning episodes (never the test episodes). A (mu/mu_w, lambda) evolution strategy
    with cumulative step-size adaptation (CMA-ES with the covariance fixed to the identity;
    Hansen 2016, "The CMA evolution strategy: a tutorial"), ``population`` gains an
    iteration, clipped to the weights' bounds [-10, 10], from the defaults with step
    ``sigma``. The best gains seen
    (the defaults included) are returned, so the tuned certificate never scores below the
    default one on the tuning episodes. Only the motor gains move: the logic (memory, colour
    match) stays hand-built, so the score is a ceiling of that construction on that layout,
    not of the brain."""
    lay = lrnn.layout(n_inputs, 2)
    lo, hi = float(lay.low[lay.slice("w_ho")].min()), float(lay.high[lay.slice("w_ho")].max())
    mean = np.array(astuple(MotorGains()), dtype=np.float64)
    n, mu = mean.size, population // 2
    w = np.log(mu + 0.5) - np.log(np.arange(1, mu + 1))
    w /= w.sum()
    mueff = 1.0 / np.sum(w**2)
    cs = (mueff + 2) / (n + mueff + 5)
    ds = 1 + 2 * max(0.0, np.sqrt((mueff - 1) / (n + 1)) - 1) + cs
    chi = np.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n))  # E|N(0, I)|
    path = np.zeros(n)
    best_x = mean.copy()
    best_f = float(score(lrnn_certificate(n_inputs, MotorGains())[None])[0])
    for _ in range(iterations):
        x = np.clip(mean + sigma * rng.standard_normal((population, n)), lo, hi)
        f = np.asarray(score(np.stack([lrnn_certificate(n_inputs, MotorGains(*r)) for r in x])))
        top = np.argsort(-f, kind="stable")[:mu]
        if f[top[0]] > best_f:
            best_x, best_f = x[top[0]].copy(), float(f[top[0]])
        step = w @ x[top] - mean
        path = (1 - cs) * path + np.sqrt(cs * (2 - cs) * mueff) * step / sigma
        sigma *= np.exp(cs / ds * (np.linalg.norm(path) / chi - 1))
        mean = mean + step
    return MotorGains(*(float(v) for v in best_x)), best_f


# pose_memory.distil(0) rounded to two decimals: the FFNN for layouts whose water lies
# clockwise of the food seen from the nest (handedness -1)
FFNN_W_IH = np.array([  # inputs (rows) -> hidden units 0-4
    [-10.00,  10.00, -10.00, -10.00,   7.71],  # angle
    [  4.35,  -9.05,   7.51,   7.47,  -5.78],  # R
    [  7.89,  -1.65,   2.19,   4.91, -10.00],  # G
    [  4.37,  -9.65,   7.61,   7.61,  -5.74],  # B
    [  1.19,  10.00, -10.00,  -1.31,   3.52],  # T_food
    [ 10.00,   0.02,  -0.19,  -0.69, -10.00],  # T_water
    [  5.83, -10.00,  -1.72,   1.53,   2.49],  # T_nest
])  # fmt: skip
FFNN_W_HO = np.array([  # hidden units (rows) -> left, right wheel
    [ 10.00, -10.00],
    [ -3.45,   7.90],
    [ 10.00,  -2.57],
    [ -9.75,   8.00],
    [ -6.47,  10.00],
])  # fmt: skip


def ffnn_certificate(hand: int = -1, n_inputs: int = 7) -> np.ndarray:
    """The FFNN genome (46 genes) of :mod:`.pose_memory`'s rules for a layout of handedness
    ``hand`` (:func:`.pose_memory.handedness`). With 2 tactile units (``n_inputs`` 6, 41
    genes) the same weights without ``T_nest``'s row: the rules' walk along the nest's edge,
    which reads it, is lost, and the robot leaves the nest on the heading it crossed it with
    (a lower bound there, well below the 3-tactile one)."""
    if n_inputs not in (6, 7):
        raise ValueError(f"n_inputs: got {n_inputs}; allowed: 7 (3 tactile units), 6 (2)")
    w_ih, w_ho = (FFNN_W_IH, FFNN_W_HO) if hand < 0 else mirror_weights(FFNN_W_IH, FFNN_W_HO)
    w_ih = w_ih[:n_inputs]  # T_nest is the last input
    lay = ffnn.layout(n_inputs, 2)
    g = np.zeros(lay.size)
    g[lay.slice("w_ih")] = w_ih.ravel()
    g[lay.slice("w_ho")] = w_ho.ravel()
    g[lay.slice("n_hidden")] = 5.0  # ceil -> 5
    return _inside(g, lay, "ffnn_certificate")


def _inside(g: np.ndarray, lay: object, what: str) -> np.ndarray:
    # not clipped: a clipped mirror or embedding would no longer be the same controller
    bad = np.flatnonzero((g < lay.low) | (g > lay.high))
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"{what}: gene {i} is {g[i]:g}; allowed: [{lay.low[i]:g}, {lay.high[i]:g}] "
            "(the construction does not fit the layout)"
        )
    return g


CERTIFICATES = {"lrnn": lrnn_certificate, "grnn": grnn_certificate}
LAYOUTS = {"ffnn": ffnn.layout, "grnn": grnn.layout, "lrnn": lrnn.layout}


def certificate_for(brain: str, landmarks: np.ndarray, n_inputs: int = 7) -> np.ndarray:
    """The brain's own construction in a layout (``landmarks``: a problem's (phases, 3, 2),
    its first phase read): the FFNN's depends on the layout's handedness. With 2 tactile
    units (``n_inputs`` 6) the GRNN has none of its own (:func:`certificates_for`)."""
    if n_inputs == 6 and brain == "grnn":
        raise ValueError("brain: got 'grnn' with 2 tactile units; allowed: 'ffnn', 'lrnn' "
                         "(the GRNN's own construction needs T_nest)")  # fmt: skip
    if brain == "ffnn":
        return ffnn_certificate(handedness(np.asarray(landmarks)[0]), n_inputs)
    return CERTIFICATES[brain](n_inputs)


def embed_ffnn(genome: np.ndarray, brain: str, n_inputs: int = 7) -> np.ndarray:
    """An FFNN genome as the same network in ``brain``'s layout: a GRNN with its context
    weights at 0, an LRNN whose one memory unit feeds nothing (``w_mh`` 0). Both compute the
    FFNN's hidden units and outputs exactly (the added terms are +0.0), so whatever an FFNN
    can do, they can, and their certificates may use it; only readings of the LRNN's memory
    differ (its unused unit, threshold 0, reads 1)."""
    src, lay = ffnn.layout(n_inputs, 2), LAYOUTS[brain](n_inputs, 2)
    g = np.zeros(lay.size)
    for name in ("w_ih", "w_ho", "n_hidden"):
        g[lay.slice(name)] = np.asarray(genome)[src.slice(name)]
    if brain == "lrnn":
        g[lay.slice("n_memory")] = 0.5  # ceil -> 1, the least the layout has
    return _inside(g, lay, f"embed_ffnn into {brain}")


def certificates_for(brain: str, landmarks: np.ndarray,
                     n_inputs: int = 7) -> dict[str, np.ndarray]:  # fmt: skip
    """Every construction of ``brain`` in a layout, by name: its own and, for the GRNN and
    the LRNN, the FFNN's embedded (:func:`embed_ffnn`). Which serves a layout best is for
    episodes other than the test ones to say (:func:`.levels.measure_levels`). With 2
    tactile units (``n_inputs`` 6) the pose memory lacks its nest rule (:func:`ffnn_
    certificate`) and the GRNN has no construction of its own: its five units are all taken
    by the 3-tactile one, which resets ``to_nest`` on ``T_nest``, and none is left for the
    nest's sight; it keeps the FFNN's."""
    pose = ffnn_certificate(handedness(np.asarray(landmarks)[0]), n_inputs)
    if brain == "ffnn":
        return {"pose memory": pose}
    embedded = embed_ffnn(pose, brain, n_inputs)
    if n_inputs == 6 and brain == "grnn":
        return {"pose memory": embedded}
    return {"own": CERTIFICATES[brain](n_inputs), "pose memory": embedded}

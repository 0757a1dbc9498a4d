"""Capacity certificates: hand-built genomes that show what each Capi & Doya brain can do.

A negative verdict ("the GA's LRNN does not follow F-N-W-N") means something only next to
what the brain can represent (DESIGN.md, invariant 8). These builders write, gene by gene in
the paper's layouts (Fig. 2), controllers whose logic can be read off their weights. Every
gene stays inside its bounds, so any search over the same layout could find them.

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

**GRNN** (76 genes): without biases or binary units, a hidden unit can hold a bit only
against a constant made by another hidden unit (a self weight of 10 on an initial context of
1 keeps it at sigmoid(10)). Five hidden units are: the constant, the ``last_food`` flip-flop
(set by ``T_food``, reset by ``T_water``), a ``to_nest`` flip-flop, and two steering units
that read the colour in view against the flip-flops; it cannot also spare a unit for the
angle, so it turns by pivot direction (sec. 4.1's strategy) instead of steering to a match.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..brains import lrnn

__all__ = ["MotorGains", "lrnn_certificate", "CERTIFICATES"]

X = {"angle": 0, "R": 1, "G": 2, "B": 3, "T_food": 4, "T_water": 5, "T_nest": 6}
BIAS1, BIAS2, TO_NEST, LAST_FOOD = 0, 1, 2, 3  # LRNN memory units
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
    """The LRNN genome (147 genes for 7 inputs) of the module docstring."""
    k = gains or MotorGains()
    lay = lrnn.layout(n_inputs, 2)
    g = np.zeros(lay.size)
    g[lay.slice("mem_lateral")] = 0.0  # no inhibition: the flip-flops are independent
    for unit in (BIAS1, BIAS2):  # thresh 0, no inputs, unconnected: always 1
        _set(lay, g, "thresh", (unit,), 0.0)
        _set(lay, g, "connect", (unit,), 0.0)
    for unit, on, off in ((TO_NEST, ("T_food", "T_water"), ("T_nest",)),
                          (LAST_FOOD, ("T_food",), ("T_water",))):  # fmt: skip
        for name in on:
            _set(lay, g, "w_im", (X[name], unit), 10.0)
        for name in off:
            _set(lay, g, "w_im", (X[name], unit), -10.0)
        _set(lay, g, "mem_self", (unit,), 5.0)
        _set(lay, g, "thresh", (unit,), 0.7)
        _set(lay, g, "connect", (unit,), 1.0)
        _set(lay, g, "m0", (unit,), 0.0)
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
    g[lay.slice("n_memory")] = 3.5  # ceil -> 4
    return np.clip(g, lay.low, lay.high)


CERTIFICATES = {"lrnn": lrnn_certificate}

"""A memoryless controller that follows food, nest, water, nest in the fixed world: the body's
pose holds the bit the FFNN has no unit for.

Which way to leave the nest depends on whether the robot came from the food or the water, and
an FFNN's outputs are a function of the present inputs only. But the robot's pose is a state
too (sec. 4.1: the FFNN "uses the layout and its heading"). :func:`pose_policy` writes that
down as seven rules on the inputs ``angle, R, G, B, T_food, T_water, T_nest``, for a layout
whose water lies clockwise of its food as seen from the nest (the other handedness is the
exact mirror image, :func:`mirror_inputs`), highest precedence first:

====================================  =====================================================
inputs                                wheels
====================================  =====================================================
nest in view, on the nest (T_nest)    pivot right
nest in view                          hold it 20 deg off centre on the side it is on
on the food (T_food)                  pivot left
on the water (T_water)                pivot right
food or water in view                 steer to it (turn 0.05 per deg of bearing)
on the nest, nothing in view          pivot left
nothing in view                       arc left (wheels 0.6, 1)
====================================  =====================================================

Why it works: the pivot on the food turns left, so the nest comes into view on the left and
is held there; from the water the pivot turns right and the nest is held on the right. Held
off centre, the nest bends the approach, so the robot reaches it from a different side
after each (below it after the food, right of it after the water, in layout 0). On the nest
the two pivots alternate (right while the nest is in view, left when it is not), which walks
the robot along the nest's edge and out of it, away from the side it came in, toward the
landmark over there. The side the nest is held on is the memory; the environment keeps it.

So a controller with no internal state can follow the sequence in the fixed world: on ten
layouts its FFNN genome (``certificates.ffnn_certificate``) scores 17.7 on the test episodes
(nest alternation 0.93-0.98 a layout) and 17.9 on 200 confirmation episodes a layout. In the
changing world it does not (7.7, alternation 0.6): when food and water swap places, the
layout's handedness swaps with them, and for that third of the episode the same rules lead
to the wrong side. That is one construction, a lower bound; searched FFNNs score more there.

How the rules were found: a grid over their discrete choices (which way to pivot on each
landmark, what to do on the nest with and without it in view, how far off centre to hold
the nest), 216 combinations on 5 test episodes of layout 0, checked on 5 more test episodes
of every layout. Test episodes chose them, so the confirmation episodes, which nothing has
seen, are the reading to trust (docs/capi-doya-2005.md, "What each brain can represent").
The constants are for the paper's world (a 90 deg view, the default ``ForagingParams``).

:func:`distil` puts the rules into the FFNN's 46 genes (7 inputs, 5 sigmoid hidden units, no
biases, weights in [-10, 10]): behavioural cloning with DAgger (Ross et al. 2011): the rules'
wheels as targets on the states of rule-driven episodes, then on the states the network
itself visits, fitted by Adam with the weights clipped to their bounds, from weights drawn
by ``np.random.default_rng(init_seed)``. It fits on the run's *tuning* episodes
(``seeding.tuning_seeds``, the first :data:`DISTIL_EPISODES`), never test or selection ones.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ...seeding import tuning_seeds
from ...worlds.foraging import ForagingParams, make_world
from ...worlds.foraging import stepping as K

__all__ = ["handedness", "mirror_inputs", "pose_policy", "distil", "mirror_weights", "act"]

DISTIL_EPISODES = 24  # the tuning episodes distil() fits on by default: 6 x (1 + 3 rounds)
HOLD_DEG = 20.0  # the nest is held this far off centre
GAIN = 0.05  # turn per degree of bearing
PIVOT_LEFT, PIVOT_RIGHT, ARC_LEFT = (0.0, 1.0), (1.0, 0.0), (0.6, 1.0)
HALF_VIEW_DEG = 45.0  # the angle input spans the 90 deg view: 0 right edge, 1 left edge


def handedness(landmarks: np.ndarray) -> int:
    """-1 when the water lies clockwise of the food seen from the nest, +1 otherwise;
    ``landmarks``: (3, 2) food, water, nest positions (one phase of a layout)."""
    uf, uw = landmarks[0] - landmarks[2], landmarks[1] - landmarks[2]
    return -1 if uf[0] * uw[1] - uf[1] * uw[0] < 0 else 1


def mirror_inputs(x: np.ndarray) -> np.ndarray:
    """The inputs seen in the mirror image of the world: the angle of a landmark in view
    becomes 1 - angle (0 stays 0 when none is in view); colours and touch are unchanged."""
    out = np.array(x, dtype=np.float64, copy=True)
    seen = out[:, 1:4].sum(axis=1) > 0
    out[seen, 0] = 1.0 - out[seen, 0]
    return out


def _steer(turn: np.ndarray) -> np.ndarray:
    t = np.clip(turn, -1.0, 1.0)  # > 0: left (the left wheel slows)
    return np.stack([np.where(t > 0, 1.0 - t, 1.0), np.where(t > 0, 1.0, 1.0 + t)], axis=1)


def pose_policy(x: np.ndarray, hand: int = -1) -> np.ndarray:
    """Wheels (n, 2) in [0, 1] for inputs ``x`` (n, 7) by the rules of the module docstring;
    ``hand``: the layout's :func:`handedness` (the rules are written for -1)."""
    x = np.atleast_2d(np.asarray(x, dtype=np.float64))
    if hand > 0:
        x = mirror_inputs(x)
    a, red, green, blue, t_food, t_water, t_nest = x.T
    bearing = (a - 0.5) * 2.0 * HALF_VIEW_DEG  # deg, > 0: on the left
    held = bearing - np.where(bearing > 0, HOLD_DEG, -HOLD_DEG)
    rules = (  # lowest precedence first: each later rule overrides where it applies
        (np.ones_like(a, dtype=bool), np.broadcast_to(ARC_LEFT, x[:, :2].shape)),
        (t_nest > 0, np.broadcast_to(PIVOT_LEFT, x[:, :2].shape)),
        ((red > 0) | (blue > 0), _steer(GAIN * bearing)),
        (t_water > 0, np.broadcast_to(PIVOT_RIGHT, x[:, :2].shape)),
        (t_food > 0, np.broadcast_to(PIVOT_LEFT, x[:, :2].shape)),
        (green > 0, _steer(GAIN * held)),
        ((green > 0) & (t_nest > 0), np.broadcast_to(PIVOT_RIGHT, x[:, :2].shape)),
    )
    wheels = np.empty((x.shape[0], 2))
    for where, value in rules:
        wheels[where] = value[where]
    return wheels[:, ::-1].copy() if hand > 0 else wheels


def _sigmoid(z: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-z))


def act(w_ih: np.ndarray, w_ho: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The FFNN's wheels for inputs ``x`` (n, 7) (eq. 1-2 without biases)."""
    return _sigmoid(_sigmoid(x @ w_ih) @ w_ho)


def mirror_weights(w_ih: np.ndarray, w_ho: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The network that acts in the mirrored world as ``(w_ih, w_ho)`` acts in this one,
    exactly: the angle's weight w becomes -w on the angle and +w on each colour (a landmark
    in view makes R + G + B = 1, so w a becomes w (1 - a)), and the wheels swap."""
    m = np.array(w_ih, dtype=np.float64, copy=True)
    m[0] = -w_ih[0]
    m[1:4] += w_ih[0]
    return m, np.array(w_ho, dtype=np.float64)[:, ::-1].copy()


def _fit(x: np.ndarray, y: np.ndarray, w: list[np.ndarray], iterations: int,
         rate: float) -> list[np.ndarray]:  # fmt: skip
    """Adam on the mean squared error of the wheels, weights clipped to [-10, 10]."""
    m = [np.zeros_like(v) for v in w]
    s = [np.zeros_like(v) for v in w]
    for it in range(1, iterations + 1):
        h = _sigmoid(x @ w[0])
        o = _sigmoid(h @ w[1])
        d_o = 2.0 * (o - y) / len(x) * o * (1.0 - o)
        d_h = d_o @ w[1].T * h * (1.0 - h)
        for k, grad in enumerate((x.T @ d_h, h.T @ d_o)):
            m[k] = 0.9 * m[k] + 0.1 * grad
            s[k] = 0.999 * s[k] + 0.001 * grad * grad
            step = (m[k] / (1 - 0.9**it)) / (np.sqrt(s[k] / (1 - 0.999**it)) + 1e-8)
            w[k] = np.clip(w[k] - rate * step, -10.0, 10.0)
    return w


def _visited(run_seed: int, seeds: np.ndarray,
             driver: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:  # fmt: skip
    """The inputs (steps x episodes, 7) of the fixed-world episodes ``seeds`` on the layout
    of ``run_seed``, the wheels set by ``driver`` (the compiled world, stepped from outside
    as ``interop.ForagingVectorEnv`` steps it)."""
    params = ForagingParams(environment="fixed")
    landmarks, consts = make_world(params, run_seed)
    n = len(seeds)
    f, r = np.zeros((len(K.F_ROWS), n)), np.zeros((4, n), dtype=np.uint64)
    inside, tact = np.zeros((3, n)), np.zeros((3, n))
    it, x = np.zeros((len(K.I_ROWS), n), dtype=np.int64), np.zeros((params.n_inputs, n))
    K.world_reset(np.ones(n, dtype=np.bool_), np.asarray(seeds, dtype=np.uint64), landmarks,
                  consts, f, r, inside, tact, it, x)  # fmt: skip
    states = []
    for _ in range(consts.steps):
        states.append(x.T.copy())
        wheels = np.ascontiguousarray(driver(states[-1]), dtype=np.float64)
        K.world_step(wheels, landmarks, consts, f, r, inside, tact, it, x)
    return np.concatenate(states)


def distil(run_seed: int = 0, *, rounds: int = 3, episodes: int = 6, iterations: int = 4000,
           rate: float = 0.05, init_seed: int = 0) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(w_ih (7, 5), w_ho (5, 2)) of an FFNN that imitates :func:`pose_policy` on the
    layout of ``run_seed`` (its handedness must be -1: the rules' own); ``rounds`` of DAgger
    after the first fit, ``episodes`` new tuning episodes each, every state kept."""
    rng = np.random.default_rng(init_seed)
    w = [rng.normal(0.0, 1.0, (7, 5)), rng.normal(0.0, 1.0, (5, 2))]
    seeds = tuning_seeds(run_seed, episodes * (rounds + 1))
    x = _visited(run_seed, seeds[:episodes], pose_policy)
    w = _fit(x, pose_policy(x), w, iterations, rate)
    for r in range(1, rounds + 1):
        new = _visited(run_seed, seeds[r * episodes : (r + 1) * episodes],
                       lambda obs, w=w: act(w[0], w[1], obs))  # fmt: skip
        x = np.concatenate([x, new])
        w = _fit(x, pose_policy(x), w, iterations // 2, rate)
    return w[0], w[1]

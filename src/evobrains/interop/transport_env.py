"""PettingZoo environment of the transport world, stepped by its compiled kernel.

:class:`TransportEnv` runs :func:`evobrains.worlds.transport.physics.team_step`, built from
the functions the native team rollout calls (``move_team``, ``robot_penalty``,
``robot_fitness``, ``sense``), so the grid physics is written once.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._extras import require

require("gymnasium", "evobrains.interop.TransportEnv")
pz = require("pettingzoo", "evobrains.interop.TransportEnv")
from gymnasium import spaces  # noqa: E402

from ..brains.multinet import MultinetParams  # noqa: E402
from ..worlds.transport import TransportParams  # noqa: E402
from ..worlds.transport import physics as K  # noqa: E402
from . import render as R  # noqa: E402

__all__ = ["TransportEnv"]


class TransportEnv(pz.ParallelEnv):
    """Collective table transport (Zhang et al., sec. 3-4) as a PettingZoo ``ParallelEnv``.

    ## Description
    ``n_robots`` robots on a grid start in a box at the bottom; a table stands above them,
    obstacles in between. The world of :class:`evobrains.worlds.transport.TransportProblem`
    (whose docstring is the full spec) without the brains: each agent (``robot_0``, ...) is one
    robot, its policy is yours. All robots sense the same snapshot; then they move one after
    another in index order (in carry mode the table is pushed first).

    ## Observation Space
    Per agent ``Box(0, 1, (24,), float64)``: indices 0-7 the table detector, 8-15 colleagues,
    16-23 obstacles, one per 45-degree sector (E, NE, N, NW, W, SW, S, SE); value
    ``(range + 1 - d) / range`` for the nearest object at Chebyshev distance d, 0 beyond range.

    ## Action Space
    Per agent ``Discrete(9)``: move E, NE, N, NW, W, SW, S, SE (0-7) or stay (8). A move into
    a wall, an obstacle or a colleague is a collision (the robot stays). A missing action is 8.

    ## Rewards
    Robot r's fitness F (eq. 10) as if the episode ended after this move, minus the same
    before it (0 before the first move): ``F = (bucket - A) * k_s * S - k_d * D``
    (``- k_goal * goal distance`` in carry mode), A the penalties so far (eq. 7), S the steps
    moved, D the distance to the table. So an agent's return is the native per-robot F, and
    the team's mean return is the native fitness (``TransportProblem.evaluate``).

    ## Starting State
    Start box, robots, table and obstacles from the uint64 episode seed, as in the native
    rollout: ``reset(seed=s)`` gives the layout of ``TransportProblem.trace(genome, s)``;
    ``reset()`` draws the next seed from a generator seeded by the last seeded reset.

    ## Episode End
    Never terminated; all agents are truncated after ``steps`` moves.

    ## Info
    Per agent: ``collision``, ``away``, ``out_of_sight`` (this move's penalties, 0/1) and
    ``fitness`` (F so far).

    ## Arguments
    ``TransportEnv(render_mode=None, **world)``: ``world`` are
    :class:`~evobrains.worlds.transport.TransportParams` fields; a misspelt one is a
    ``ConfigError``. ``render_mode="rgb_array"`` gives frames of the grid.
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "name": "evobrains_transport_v0",
        "is_parallelizable": True,
        "render_fps": 5,
    }

    def __init__(self, render_mode: str | None = None, **world: Any) -> None:
        self.world = TransportParams.from_dict(world)
        self._consts = self.world.consts(MultinetParams())
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: got {render_mode!r}; allowed: None, 'rgb_array'")
        self.render_mode = render_mode
        n = self.world.n_robots
        self.possible_agents = [f"robot_{r}" for r in range(n)]
        self.agents: list[str] = []
        # one space object per agent, as PettingZoo asks (its seeding relies on it)
        self.observation_spaces = {
            a: spaces.Box(0.0, 1.0, (K.N_SENSORS,), np.float64) for a in self.possible_agents
        }
        self.action_spaces = {a: spaces.Discrete(9) for a in self.possible_agents}
        self._pos = np.zeros((n, 2), dtype=np.int64)
        self._obs = np.zeros((self.world.n_obstacles, 2), dtype=np.int64)
        self._table = np.zeros(4, dtype=np.int64)
        self._flags = np.zeros((3, n), dtype=np.bool_)
        self._pen = np.zeros((n, 3), dtype=np.int64)
        self._acc = np.zeros((2, n))
        self._fit = np.zeros(n)
        self._sense = np.zeros((n, K.N_SENSORS))
        self._rng: np.random.Generator | None = None
        self.episode_seed: int | None = None
        self.t = 0

    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        return self.action_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict, dict]:
        """Start episode ``seed`` (the native uint64 episode seed), or the next drawn one."""
        if seed is not None:
            if (
                isinstance(seed, bool)
                or not isinstance(seed, (int, np.integer))
                or not (0 <= seed < 2**64)
            ):
                raise ValueError(f"seed: got {seed!r}; allowed: an integer in [0, 2**64) or None")
            self._rng = np.random.default_rng(int(seed))
            s = int(seed)
        else:
            if self._rng is None:
                self._rng = np.random.default_rng()
            s = int(self._rng.integers(2**64, dtype=np.uint64))
        self.episode_seed = s
        K.team_reset(np.uint64(s), self._consts, self._pos, self._obs, self._table)
        K.team_sense(self._pos, self._table, self._obs, self._consts, self._sense)
        self._acc[:] = 0.0
        self._fit[:] = 0.0
        self.t = 0
        self.agents = self.possible_agents[:]
        return self._observations(), {a: {} for a in self.agents}

    def step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise RuntimeError("step() with no live agents: call reset()")
        moves = np.full(self.world.n_robots, 8, dtype=np.int64)
        for a, act in actions.items():
            r = self.possible_agents.index(a)
            if not 0 <= int(act) <= 8:
                raise ValueError(f"actions[{a!r}]: got {act!r}; allowed: 0..8")
            moves[r] = int(act)
        before = self._fit.copy()
        K.team_step(
            moves,
            self._pos,
            self._table,
            self._obs,
            self._consts,
            self._flags,
            self._pen,
            self._acc,
            self._fit,
            self._sense,
        )
        self.t += 1
        done = self.t >= self.world.steps
        agents = self.agents
        obs = self._observations()
        rewards = {a: float(self._fit[r] - before[r]) for r, a in enumerate(agents)}
        infos = {
            a: {
                "collision": int(self._pen[r, 0]),
                "away": int(self._pen[r, 1]),
                "out_of_sight": int(self._pen[r, 2]),
                "fitness": float(self._fit[r]),
            }
            for r, a in enumerate(agents)
        }
        terms = dict.fromkeys(agents, False)
        truncs = dict.fromkeys(agents, done)
        if done:
            self.agents = []
        return obs, rewards, terms, truncs, infos

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        w = self.world
        return R.transport_frame(
            (w.width, w.height),
            self._pos,
            self._table,
            (w.table_width, w.table_height),
            self._obs,
            w.obstacle_size,
            self._table[2:] if w.carry else None,
        )

    def close(self) -> None:
        return None

    @property
    def state_arrays(self) -> dict[str, np.ndarray]:
        """Copies of the world: robot cells (R, 2), table corner (2,), obstacles (n, 2)."""
        return {
            "positions": self._pos.copy(),
            "table": self._table[:2].copy(),
            "obstacles": self._obs.copy(),
        }

    def _observations(self) -> dict[str, np.ndarray]:
        return {a: self._sense[self.possible_agents.index(a)].copy() for a in self.agents}

"""The transport world: detectors, moves, penalty bookkeeping, carrying, determinism."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from evobrains.brains.multinet import MultinetParams
from evobrains.params import ConfigError
from evobrains.seeding import episode_seeds
from evobrains.worlds.transport import STAT_NAMES, TransportParams, TransportProblem
from evobrains.worlds.transport import physics as K

SMALL_BRAIN = MultinetParams(rings=3, per_ring=8, som_rows=3, som_cols=3, max_iterations=10)


@pytest.fixture(scope="module")
def problem():
    return TransportProblem(TransportParams(steps=25), SMALL_BRAIN)


def test_sectors_follow_move_order():
    for a in range(8):
        assert K.sector(K.DX[a], K.DY[a]) == a
        assert K.sector(3 * K.DX[a], 3 * K.DY[a]) == a
    assert K.sector(5, 1) == 0 and K.sector(5, 3) == 1 and K.sector(1, 5) == 2


def _consts(**kw):
    return TransportParams(**kw).consts(SMALL_BRAIN)


def test_moves_collisions_and_table_block():
    tc = _consts(width=10, height=20)
    obs = np.array([[4, 4]])  # 2x2 obstacle on (4..5, 4..5)
    pos = np.array([[0, 0], [1, 0], [3, 4], [6, 9]])
    tx, ty = 5, 10  # table (5..8, 10..11)
    assert K.try_move(0, 4, pos, tx, ty, obs, tc) == (False, True)  # west wall
    assert K.try_move(0, 0, pos, tx, ty, obs, tc) == (False, True)  # colleague at (1, 0)
    assert K.try_move(2, 0, pos, tx, ty, obs, tc) == (False, True)  # obstacle
    assert K.try_move(3, 2, pos, tx, ty, obs, tc) == (False, False)  # table: blocked, no penalty
    assert K.try_move(0, 8, pos, tx, ty, obs, tc) == (False, False)  # stay
    assert K.try_move(0, 2, pos, tx, ty, obs, tc) == (True, False)
    assert tuple(pos[0]) == (0, 1)


def test_detectors_by_hand():
    tc = _consts(width=20, height=24, sensor_range=6, sight_range=16)
    pos = np.array([[5, 2], [7, 2]])
    obs = np.array([[5, 5]])
    out = np.zeros(24)
    K.sense(0, pos, 4, 14, obs, tc, out)
    assert out[2] == pytest.approx((16 + 1 - 12) / 16)  # table straight north, d = 12
    assert out[8 + 0] == pytest.approx((6 + 1 - 2) / 6)  # colleague east, d = 2
    assert out[16 + 2] == pytest.approx((6 + 1 - 3) / 6)  # obstacle north, d = 3
    assert np.count_nonzero(out) == 3  # every table and obstacle cell lies in sector N


def test_penalty_bookkeeping_adds_up(problem):
    w = problem.world
    g = problem.layout.random(np.random.default_rng(5), 1)[0]
    tr = problem.trace(g, 123)
    pen, pos = tr["penalties"], tr["positions"]
    A = (w.k_coll * pen[..., 0] + w.k_away * pen[..., 1] + w.k_sight * pen[..., 2]).sum(axis=0)
    moved = np.any(pos[1:] != pos[:-1], axis=2).sum(axis=0)
    tx, ty = tr["table"][-1]
    d = np.array([K.rect_distance(x, y, tx, ty, w.table_width, w.table_height) for x, y in pos[-1]])
    F = (w.bucket - A) * (w.k_s * moved) - w.k_d * d
    np.testing.assert_allclose(tr["robot_fitness"], F, rtol=1e-12)
    s = tr["stats"]
    assert s["fitness"] == pytest.approx(F.mean())
    assert s["collisions"] == pytest.approx(pen[..., 0].sum() / w.n_robots)
    assert s["away"] == pytest.approx(pen[..., 1].sum() / w.n_robots)
    assert s["out_of_sight"] == pytest.approx(pen[..., 2].sum() / w.n_robots)
    assert s["final_distance"] == pytest.approx(d.mean())
    # a collision leaves the robot where it was
    assert np.all(np.any(pos[1:] != pos[:-1], axis=2)[pen[..., 0] == 1] == False)  # noqa: E712
    # the compiled trace and the batch kernel agree
    st = problem.episode_stats(g[None], np.array([[123]], dtype=np.uint64))[0, 0]
    assert list(st) == [s[k] for k in STAT_NAMES]


def test_layout_is_valid(problem):
    w = problem.world
    for seed in range(20):
        tr = problem.trace(problem.layout.random(np.random.default_rng(0), 1)[0], seed)
        p0, (tx, ty) = tr["positions"][0], tr["table"][0]
        assert len({tuple(p) for p in p0}) == w.n_robots and np.all(p0[:, 1] < w.start_rows)
        assert ty == w.start_rows + w.table_gap and 0 <= tx <= w.width - w.table_width
        for _, oy in tr["obstacles"]:
            assert w.start_rows < oy and oy + w.obstacle_size <= ty


def test_carry_pushing():
    tc = _consts(carry=True, carry_robots=2, width=12, height=24)
    pos = np.array([[4, 9], [5, 9], [9, 0]])
    obs = np.zeros((0, 2), dtype=np.int64)
    pushed, moved = np.zeros(3, dtype=np.bool_), np.zeros(3, dtype=np.bool_)
    # one pusher is not enough
    assert K.push_table(np.array([2, 8, 8]), pos, 4, 10, obs, tc, pushed, moved) == (4, 10)
    # two pushing north move the table north, and follow it
    assert K.push_table(np.array([2, 2, 8]), pos, 4, 10, obs, tc, pushed, moved) == (4, 11)
    assert pushed.tolist() == [True, True, False] and moved.tolist() == [True, True, False]
    assert pos[:2].tolist() == [[4, 10], [5, 10]]


def test_carry_world_runs():
    p = TransportProblem(TransportParams(carry=True, steps=20, height=26), SMALL_BRAIN)
    g = p.layout.random(np.random.default_rng(2), 4)
    st = p.episode_stats(g, np.arange(8, dtype=np.uint64).reshape(4, 2))
    assert np.all(st[..., K.ST_GOAL] >= 0) and np.all(np.isfinite(st))


def test_threads_and_batches_do_not_change_results(problem):
    g = problem.layout.random(np.random.default_rng(9), 6)
    seeds = episode_seeds(7, 0, np.arange(6), 2)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = problem.episode_stats(g, seeds)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = problem.episode_stats(g, seeds)
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(one, two)
    part = problem.episode_stats(g[3:5], seeds[3:5])
    assert np.array_equal(part, one[3:5])


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"n_robots": 20}, "n_robots"),
        ({"table_gap": 3}, "table_gap"),
        ({"height": 10}, "height"),
        ({"start_width": 30}, "start_width"),
        ({"carry": True, "carry_robots": 5}, "carry_robots"),
        ({"carry": True, "height": 16}, "height"),
    ],
)
def test_impossible_layouts_are_one_line_errors(changes, field):
    with pytest.raises(ConfigError, match=rf"^world\.{field}: got .*; allowed: ") as e:
        TransportParams.from_dict(changes, prefix="world.")
    assert "\n" not in str(e.value)


def test_task_and_presets():
    from evobrains.config import load_config
    from evobrains.tasks import Problem, build_problem

    for name in ("transport-paper", "transport-carry"):
        c = load_config(name)
        assert c.run.task == "transport" and c.run.generations == 200
        assert c.run.algorithm == "steady_state" and c.algorithm.replace_fraction == 0.05
    assert load_config("transport-carry").sections["world"].carry
    assert not load_config("transport-paper").sections["world"].carry
    p = build_problem(load_config("transport-paper", ["world.steps=5"]).problem_spec())
    assert isinstance(p, Problem)
    assert p.describe(p.layout.random(np.random.default_rng(0), 1)[0])["neurons"] == 84

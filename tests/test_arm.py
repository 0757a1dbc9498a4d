import numpy as np
import pytest

from evobrains.params import ConfigError
from evobrains.worlds.arm import Arm, ArmParams, Teacher


@pytest.fixture(scope="module")
def arm():
    return Arm()


def test_grid_has_1000_targets_on_the_fidelity_grid(arm):
    idx = arm.grid_indices()
    pos = arm.positions(idx)
    assert idx.shape == (1000, 3) and len(np.unique(arm.target_ids(idx))) == 1000
    assert np.array_equal(arm.target_ids(idx), np.arange(1000))
    assert pos.min(axis=0).tolist() == [150, -90, 100]
    assert pos.max(axis=0).tolist() == [330, 90, 280]


def test_inverse_then_forward_kinematics_returns_every_grid_target(arm):
    pos = arm.positions(arm.grid_indices())
    ang = arm.inverse_kinematics(pos)
    assert np.abs(arm.forward_kinematics(ang) - pos).max() < 1e-9
    # The hand points straight down and the elbow is up (bent down from the upper arm).
    assert np.allclose(ang[:, 1] + ang[:, 2] + ang[:, 3], -90.0)
    assert np.all(ang[:, 2] < 0)


def test_round_trip_off_the_grid_and_forward_first():
    arm = Arm(ArmParams(hand_pitch=-60.0))
    rng = np.random.default_rng(3)
    pos = np.column_stack(
        [rng.uniform(150, 330, 200), rng.uniform(-90, 90, 200), rng.uniform(100, 280, 200)]
    )
    ang = arm.inverse_kinematics(pos)
    assert np.abs(arm.forward_kinematics(ang) - pos).max() < 1e-9
    # FK then IK recovers elbow-up postures with the fixed hand pitch.
    assert np.allclose(arm.inverse_kinematics(arm.forward_kinematics(ang)), ang)


def test_forward_kinematics_by_hand():
    arm = Arm()
    # Arm stretched horizontally along x, hand down: tip at (250 + 160, 0, 300 - 72).
    tip = arm.forward_kinematics([[0.0, 0.0, 0.0, -90.0]])[0]
    assert np.allclose(tip, [410.0, 0.0, 228.0])
    tip = arm.forward_kinematics([[90.0, 90.0, -90.0, -90.0]])[0]
    assert np.allclose(tip, [0.0, 160.0, 300.0 + 250.0 - 72.0])


def test_input_code_round_trip_and_bit_counts(arm):
    idx = arm.grid_indices()
    X = arm.encode_inputs(idx)
    assert X.shape == (1000, 30) and arm.n_inputs == 30
    assert np.all(X.sum(axis=1) == 3)
    for c in range(3):
        assert np.all(X[:, 10 * c : 10 * c + 10].sum(axis=1) == 1)
    assert np.array_equal(arm.decode_inputs(X), idx)
    assert X[0, [0, 10, 20]].tolist() == [1, 1, 1]


@pytest.mark.parametrize("code", ["binary", "gray"])
def test_output_code_round_trip(code):
    arm = Arm(ArmParams(angle_code=code))
    ang = arm.inverse_kinematics(arm.positions(arm.grid_indices()))
    Y = arm.encode_angles(ang)
    assert Y.shape == (1000, 24) and arm.n_outputs == 24
    assert set(np.unique(Y)) <= {0.0, 1.0}
    q = arm.quantise(ang)
    assert q.min() == 0 and q.max() == 63  # the code spans each joint's range on the grid
    assert np.array_equal(arm.decode_levels(Y), q)
    step = (arm.angle_high - arm.angle_low) / 63
    assert np.all(np.abs(arm.decode_angles(Y) - ang) <= step / 2 + 1e-9)
    # Every level survives encode -> decode exactly.
    levels = np.repeat(np.arange(64)[:, None], 4, axis=1)
    again = arm.decode_levels(arm.encode_angles(arm.dequantise(levels)))
    assert np.array_equal(again, levels)


def test_binary_and_gray_codes_differ_as_they_should():
    lv = np.repeat(np.arange(64)[:, None], 4, axis=1)
    b = Arm(ArmParams(angle_code="binary"))
    g = Arm(ArmParams(angle_code="gray"))
    yb = b.encode_angles(b.dequantise(lv))[:, :6]
    yg = g.encode_angles(g.dequantise(lv))[:, :6]
    assert yb[5].tolist() == [0, 0, 0, 1, 0, 1]  # 5, most significant bit first
    assert np.all(np.abs(np.diff(yg, axis=0)).sum(axis=1) == 1)  # Gray: one bit per step
    assert np.abs(np.diff(yb, axis=0)).sum(axis=1).max() == 6


def test_code_resolution_is_small(arm):
    r = arm.code_resolution()
    assert 0 < r["angle_error_deg"] < 0.5
    assert 0 < r["hand_error_mm"] < 5


def test_bad_targets_get_one_line_errors(arm):
    with pytest.raises(ValueError, match=r"target: got \(151, 0, 100\) mm; allowed: a grid point"):
        arm.index_of([[151.0, 0.0, 100.0]])
    with pytest.raises(ValueError, match="target: got .* allowed: a grid point"):
        arm.index_of([[350.0, 0.0, 100.0]])
    with pytest.raises(ValueError, match=r"out of reach"):
        arm.inverse_kinematics([[1000.0, 0.0, 100.0]])
    with pytest.raises(ValueError, match=r"waist axis"):
        arm.inverse_kinematics([[0.0, 0.0, 300.0]])
    with pytest.raises(ValueError, match=r"grid indices: got \(0, 10, 0\); allowed: each in 0..9"):
        arm.encode_inputs(np.array([[0, 10, 0]]))
    assert np.array_equal(arm.index_of([[170.0, -90.0, 280.0]]), [[1, 0, 9]])


def test_params_are_checked():
    with pytest.raises(ConfigError, match="^arm.angle_code: got 'thermo'; allowed: one of"):
        ArmParams.from_dict({"angle_code": "thermo"}, prefix="arm.")
    with pytest.raises(ConfigError, match="forearm: got -1"):
        ArmParams(forearm=-1.0)
    with pytest.raises(ConfigError, match="grid_step: .* is not"):
        ArmParams(upper_arm=100.0)  # too short to reach the grid
    assert ArmParams.from_dict({"grid_n": 5}).grid_n == 5
    assert Arm(ArmParams(grid_n=5)).n_inputs == 15


def test_teacher_counts_distinct_queries(arm):
    t = Teacher(arm)
    idx = np.array([[0, 0, 0], [1, 2, 3], [0, 0, 0]])
    ang, code = t(idx)
    assert t.queries == 2 and t.calls == 3
    t(np.array([[1, 2, 3]]))
    assert t.queries == 2 and t.calls == 4
    assert t.asked.tolist() == [0, 123]
    assert np.allclose(arm.forward_kinematics(ang), arm.positions(idx))
    assert np.array_equal(code, arm.encode_angles(ang))

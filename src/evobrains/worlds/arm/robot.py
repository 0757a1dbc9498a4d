"""RV-M1-like robot arm: kinematics, a simulated teacher and the network's codes.

Zhang et al., "Active learning agents", sec. 2 (the arm of Zhang 1993): an RV-M1 arm with 5
degrees of freedom, of which the waist, shoulder, elbow and wrist pitch are used; a network with
30 binary inputs for the target (Px, Py, Pz) and 24 binary outputs for the joint angles
(theta1..theta4); a simulated teacher "which led the arm to the desired position and measured
the joint angles"; 1000 possible examples. Readings and defaults: docs/fidelity.md (robot arm).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...params import Interval, Options, Params, param

__all__ = [
    "ArmParams",
    "Arm",
    "Teacher",
    "JOINTS",
    "GridIndex",
    "Positions",
    "Angles",
    "Codes",
]

GridIndex = np.ndarray  # (N, 3) int64: cell indices (ix, iy, iz), each in [0, grid_n)
Positions = np.ndarray  # (N, 3) float64: (x, y, z) in mm, base frame
Angles = np.ndarray  # (N, 4) float64: (waist, shoulder, elbow, wrist pitch) in degrees
Codes = np.ndarray  # (N, B) float64 of 0.0 / 1.0

JOINTS = ("waist", "shoulder", "elbow", "wrist_pitch")


@dataclass(frozen=True)
class ArmParams(Params):
    """Geometry, workspace grid and codes of the arm (defaults: notes/fidelity.md sec. 2)."""

    shoulder_height: float = param(
        300.0, Interval(float, 0, None, closed="neither"), "shoulder axis above the base, mm"
    )
    upper_arm: float = param(
        250.0, Interval(float, 0, None, closed="neither"), "shoulder-to-elbow length, mm"
    )
    forearm: float = param(
        160.0, Interval(float, 0, None, closed="neither"), "elbow-to-wrist length, mm"
    )
    hand: float = param(
        72.0, Interval(float, 0, None, closed="left"), "wrist-pitch axis to hand tip, mm"
    )
    hand_pitch: float = param(
        -90.0,
        Interval(float, -180, 180),
        "absolute hand pitch (shoulder + elbow + wrist), deg; -90 = pointing straight down",
    )
    grid_n: int = param(10, Interval(int, 2, 64), "grid cells per axis (inputs = 3 x grid_n)")
    grid_step: float = param(
        20.0, Interval(float, 0, None, closed="neither"), "spacing of grid points, mm"
    )
    x_min: float = param(150.0, Interval(float), "first grid x, mm")
    y_min: float = param(-90.0, Interval(float), "first grid y, mm")
    z_min: float = param(100.0, Interval(float), "first grid z (hand tip height), mm")
    angle_bits: int = param(6, Interval(int, 1, 16), "output bits per joint angle")
    angle_code: str = param("binary", Options(("binary", "gray")), "bit code of a quantised angle")

    def _check_fields(self) -> None:
        # Every grid point must be reachable, else the teacher could not label it.
        pos = _grid_positions(self)
        dist = _wrist_distance(self, pos)
        reach_hi = self.upper_arm + self.forearm
        reach_lo = abs(self.upper_arm - self.forearm)
        bad = (dist > reach_hi) | (dist < reach_lo) | (np.hypot(pos[:, 0], pos[:, 1]) == 0)
        if bad.any():
            p = pos[np.argmax(bad)]
            self._fail(
                "grid_step",
                self.grid_step,
                f"a grid whose points are all reachable; ({p[0]:g}, {p[1]:g}, {p[2]:g}) mm "
                f"is not (wrist at {dist[np.argmax(bad)]:.1f} mm from the shoulder, "
                f"reach {reach_lo:g}..{reach_hi:g} mm)",
            )


def _grid_positions(p: ArmParams) -> Positions:
    n = p.grid_n
    idx = np.stack(np.unravel_index(np.arange(n**3), (n, n, n)), axis=1)
    return np.array([p.x_min, p.y_min, p.z_min]) + p.grid_step * idx


def _wrist_distance(p: ArmParams, pos: Positions) -> np.ndarray:
    """Distance from the shoulder axis to the wrist-pitch axis for hand tips at ``pos``."""
    r, dz = _wrist_rz(p, pos)
    return np.hypot(r, dz)


def _wrist_rz(p: ArmParams, pos: Positions) -> tuple[np.ndarray, np.ndarray]:
    phi = np.radians(p.hand_pitch)
    r = np.hypot(pos[:, 0], pos[:, 1]) - p.hand * np.cos(phi)
    dz = pos[:, 2] - p.hand * np.sin(phi) - p.shoulder_height
    return r, dz


def _gray(q: np.ndarray) -> np.ndarray:
    return q ^ (q >> 1)


def _ungray(g: np.ndarray, bits: int) -> np.ndarray:
    q = g.copy()
    shift = 1
    while shift < bits:
        q ^= q >> shift
        shift <<= 1
    return q


class Arm:
    """An RV-M1-like arm with four joints, a 3-D grid of targets and binary codes.

    ## Description
    Waist (theta1) turns the arm about the vertical base axis; shoulder (theta2), elbow
    (theta3) and wrist pitch (theta4) move it in the vertical plane. The shoulder axis is
    ``shoulder_height`` above the base; links ``upper_arm``, ``forearm`` and ``hand`` follow.
    The hand keeps the absolute pitch ``hand_pitch`` (theta2 + theta3 + theta4, -90 deg:
    pointing straight down) and the elbow is up, so every target has one posture.
    Targets are the ``grid_n**3`` points ``x_min + i * grid_step`` (likewise y, z), 1000 by
    default, all reachable.

    ## Angles (degrees)
    ========  ============  ==============================================
    index     name          meaning
    ========  ============  ==============================================
    0         waist         atan2(y, x), about the vertical axis
    1         shoulder      upper arm above the horizontal
    2         elbow         forearm relative to upper arm (< 0: bent down)
    3         wrist_pitch   hand relative to forearm
    ========  ============  ==============================================

    ## Observations: the input code (``3 * grid_n`` bits, 30 by default)
    ========  ========  ============================================
    bits      name      meaning
    ========  ========  ============================================
    0..9      x         one-hot: bit ``i`` set when x = x_min + 20 i
    10..19    y         one-hot: bit ``10 + j`` for y = y_min + 20 j
    20..29    z         one-hot: bit ``20 + k`` for z = z_min + 20 k
    ========  ========  ============================================

    ## Actions: the output code (``4 * angle_bits`` bits, 24 by default)
    Joint ``j`` occupies bits ``j * angle_bits ...``, most significant first. Its angle is
    quantised to ``2**angle_bits`` levels spanning exactly that joint's range over the grid
    (:attr:`angle_low` .. :attr:`angle_high`), then written in plain binary or Gray code
    (``angle_code``). Decoding thresholds each output at 0.5 and maps the level back to the
    angle; :meth:`code_resolution` gives the error the code alone leaves.

    ## Teacher
    :class:`Teacher` labels a target by inverse kinematics (closed form), the simulation of
    leading the arm there and reading its joint angles; it counts its distinct queries.

    ## Arguments
    ``params``: an :class:`ArmParams` (see its fields for units and bounds).
    """

    def __init__(self, params: ArmParams | None = None) -> None:
        self.p = params if params is not None else ArmParams()
        ang = self.inverse_kinematics(self.positions(self.grid_indices()))
        self.angle_low = ang.min(axis=0)  # (4,) deg
        self.angle_high = ang.max(axis=0)  # (4,) deg
        # A joint that does not move over the grid still needs a non-empty range.
        flat = self.angle_high - self.angle_low < 1e-9
        self.angle_high = np.where(flat, self.angle_low + 1.0, self.angle_high)

    # -- sizes ---------------------------------------------------------------------------------
    @property
    def n_inputs(self) -> int:
        return 3 * self.p.grid_n

    @property
    def n_outputs(self) -> int:
        return 4 * self.p.angle_bits

    @property
    def n_targets(self) -> int:
        return self.p.grid_n**3

    @property
    def grid_shape(self) -> tuple[int, int, int]:
        n = self.p.grid_n
        return (n, n, n)

    # -- grid ----------------------------------------------------------------------------------
    def grid_indices(self) -> GridIndex:
        """All ``(grid_n**3, 3)`` cell indices, x slowest; row ``r`` is target id ``r``."""
        n = self.p.grid_n
        return np.stack(np.unravel_index(np.arange(n**3), (n, n, n)), axis=1).astype(np.int64)

    def target_ids(self, idx: GridIndex) -> np.ndarray:
        """(N,) target ids (rows of :meth:`grid_indices`) of cell indices."""
        idx = self.check_indices(idx)
        return np.ravel_multi_index(tuple(idx.T), self.grid_shape).astype(np.int64)

    def check_indices(self, idx: GridIndex) -> GridIndex:
        idx = np.asarray(idx)
        if idx.ndim != 2 or idx.shape[1] != 3:
            raise ValueError(f"grid indices: got shape {idx.shape}; allowed: (N, 3)")
        if not np.issubdtype(idx.dtype, np.integer):
            raise ValueError(f"grid indices: got dtype {idx.dtype}; allowed: integers")
        bad = (idx < 0) | (idx >= self.p.grid_n)
        if bad.any():
            row = idx[np.argmax(bad.any(axis=1))]
            raise ValueError(
                f"grid indices: got {tuple(int(v) for v in row)}; "
                f"allowed: each in 0..{self.p.grid_n - 1}"
            )
        return idx.astype(np.int64)

    def positions(self, idx: GridIndex) -> Positions:
        """Hand-tip positions (mm) of grid cells."""
        idx = np.asarray(idx)
        origin = np.array([self.p.x_min, self.p.y_min, self.p.z_min])
        return origin + self.p.grid_step * idx.astype(np.float64)

    def index_of(self, pos: Positions, *, tol: float = 1e-6) -> GridIndex:
        """Grid cells of positions (mm); a point off the grid is an error."""
        pos = np.asarray(pos, dtype=np.float64).reshape(-1, 3)
        origin = np.array([self.p.x_min, self.p.y_min, self.p.z_min])
        f = (pos - origin) / self.p.grid_step
        idx = np.rint(f).astype(np.int64)
        off = (np.abs(f - idx) > tol / self.p.grid_step) | (idx < 0) | (idx >= self.p.grid_n)
        if off.any():
            p = pos[np.argmax(off.any(axis=1))]
            hi = origin + self.p.grid_step * (self.p.grid_n - 1)
            raise ValueError(
                f"target: got ({p[0]:g}, {p[1]:g}, {p[2]:g}) mm; allowed: a grid point, "
                f"x in {origin[0]:g}..{hi[0]:g}, y in {origin[1]:g}..{hi[1]:g}, "
                f"z in {origin[2]:g}..{hi[2]:g} in steps of {self.p.grid_step:g} mm"
            )
        return idx

    # -- kinematics ----------------------------------------------------------------------------
    def forward_kinematics(self, angles: Angles) -> Positions:
        """Hand-tip positions (mm) of joint angles (deg), batch first."""
        a = np.radians(np.asarray(angles, dtype=np.float64).reshape(-1, 4))
        p = self.p
        s1 = a[:, 1]
        s2 = s1 + a[:, 2]
        s3 = s2 + a[:, 3]
        r = p.upper_arm * np.cos(s1) + p.forearm * np.cos(s2) + p.hand * np.cos(s3)
        z = (
            p.shoulder_height
            + p.upper_arm * np.sin(s1)
            + p.forearm * np.sin(s2)
            + p.hand * np.sin(s3)
        )
        return np.stack([r * np.cos(a[:, 0]), r * np.sin(a[:, 0]), z], axis=1)

    def inverse_kinematics(self, pos: Positions) -> Angles:
        """Joint angles (deg) that put the hand tip at ``pos`` (mm), hand pitch fixed, elbow up.

        Any reachable point is accepted (not only grid points); an unreachable one is an error.
        """
        pos = np.asarray(pos, dtype=np.float64).reshape(-1, 3)
        p = self.p
        r, dz = _wrist_rz(p, pos)
        d2 = r * r + dz * dz
        c3 = (d2 - p.upper_arm**2 - p.forearm**2) / (2.0 * p.upper_arm * p.forearm)
        on_axis = np.hypot(pos[:, 0], pos[:, 1]) < 1e-9
        bad = (np.abs(c3) > 1.0 + 1e-12) | on_axis
        if bad.any():
            q = pos[np.argmax(bad)]
            why = "on the waist axis" if on_axis[np.argmax(bad)] else "out of reach"
            raise ValueError(
                f"target: got ({q[0]:g}, {q[1]:g}, {q[2]:g}) mm ({why}); allowed: a point whose "
                f"wrist lies {abs(p.upper_arm - p.forearm):g}..{p.upper_arm + p.forearm:g} mm "
                "from the shoulder axis, off the waist axis"
            )
        t3 = -np.arccos(np.clip(c3, -1.0, 1.0))  # elbow up: forearm bent down from upper arm
        t2 = np.arctan2(dz, r) - np.arctan2(
            p.forearm * np.sin(t3), p.upper_arm + p.forearm * np.cos(t3)
        )
        t1 = np.arctan2(pos[:, 1], pos[:, 0])
        t4 = np.radians(p.hand_pitch) - t2 - t3
        return np.degrees(np.stack([t1, t2, t3, t4], axis=1))

    # -- codes ---------------------------------------------------------------------------------
    def encode_inputs(self, idx: GridIndex) -> Codes:
        """(N, 3 grid_n) one-hot codes of grid cells."""
        idx = self.check_indices(idx)
        n = self.p.grid_n
        out = np.zeros((idx.shape[0], 3 * n))
        rows = np.arange(idx.shape[0])
        for c in range(3):
            out[rows, c * n + idx[:, c]] = 1.0
        return out

    def decode_inputs(self, X: Codes) -> GridIndex:
        """Grid cells of input codes (the largest bit of each coordinate's group wins)."""
        X = np.asarray(X, dtype=np.float64)
        n = self.p.grid_n
        if X.ndim != 2 or X.shape[1] != 3 * n:
            raise ValueError(f"input codes: got shape {X.shape}; allowed: (N, {3 * n})")
        return np.argmax(X.reshape(-1, 3, n), axis=2).astype(np.int64)

    def quantise(self, angles: Angles) -> np.ndarray:
        """(N, 4) integer levels in [0, 2**angle_bits) of angles (deg), clipped to the range."""
        a = np.asarray(angles, dtype=np.float64).reshape(-1, 4)
        top = 2**self.p.angle_bits - 1
        f = (a - self.angle_low) / (self.angle_high - self.angle_low)
        return np.clip(np.rint(f * top), 0, top).astype(np.int64)

    def dequantise(self, levels: np.ndarray) -> Angles:
        top = 2**self.p.angle_bits - 1
        return self.angle_low + np.asarray(levels, dtype=np.float64) / top * (
            self.angle_high - self.angle_low
        )

    def encode_angles(self, angles: Angles) -> Codes:
        """(N, 4 angle_bits) output codes of joint angles (deg)."""
        q = self.quantise(angles)
        if self.p.angle_code == "gray":
            q = _gray(q)
        bits = self.p.angle_bits
        shifts = np.arange(bits - 1, -1, -1)  # most significant bit first
        out = (q[:, :, None] >> shifts) & 1
        return out.reshape(q.shape[0], 4 * bits).astype(np.float64)

    def decode_levels(self, Y: Codes) -> np.ndarray:
        """(N, 4) levels of network outputs, each thresholded at 0.5."""
        Y = np.asarray(Y, dtype=np.float64)
        bits = self.p.angle_bits
        if Y.ndim != 2 or Y.shape[1] != 4 * bits:
            raise ValueError(f"output codes: got shape {Y.shape}; allowed: (N, {4 * bits})")
        b = (Y.reshape(-1, 4, bits) >= 0.5).astype(np.int64)
        q = (b << np.arange(bits - 1, -1, -1)).sum(axis=2)
        return _ungray(q, bits) if self.p.angle_code == "gray" else q

    def decode_angles(self, Y: Codes) -> Angles:
        """Joint angles (deg) of network outputs (or exact codes)."""
        return self.dequantise(self.decode_levels(Y))

    def code_resolution(self) -> dict[str, float]:
        """Errors that the output code alone leaves on the grid: the floor of any learner."""
        idx = self.grid_indices()
        pos = self.positions(idx)
        ang = self.inverse_kinematics(pos)
        dec = self.decode_angles(self.encode_angles(ang))
        hand = np.linalg.norm(self.forward_kinematics(dec) - pos, axis=1)
        return {
            "angle_error_deg": float(np.abs(dec - ang).mean()),
            "hand_error_mm": float(hand.mean()),
            "hand_error_max_mm": float(hand.max()),
        }


class Teacher:
    """The simulated teacher: leads the arm to a target (inverse kinematics), reads the angles.

    ``teacher(idx)`` returns ``(angles (N, 4) deg, codes (N, 4 angle_bits))``. It remembers what
    it was asked: :attr:`queries` counts distinct targets labelled, :attr:`calls` every target
    asked (repeats included); :attr:`asked` lists target ids in order of first query.
    """

    def __init__(self, arm: Arm) -> None:
        self.arm = arm
        self.calls = 0
        self._seen: dict[int, int] = {}  # target id -> order of first query

    @property
    def queries(self) -> int:
        return len(self._seen)

    @property
    def asked(self) -> np.ndarray:
        return np.fromiter(self._seen, dtype=np.int64, count=len(self._seen))

    def restore(self, asked: np.ndarray, calls: int) -> None:
        """Continue from a checkpoint: ``asked`` (target ids in order of first query, as
        :attr:`asked` gave them) and ``calls``."""
        self._seen = {int(t): order for order, t in enumerate(np.asarray(asked).tolist())}
        self.calls = int(calls)

    def __call__(self, idx: GridIndex) -> tuple[Angles, Codes]:
        ids = self.arm.target_ids(idx)
        self.calls += ids.size
        for t in ids.tolist():
            self._seen.setdefault(t, len(self._seen))
        ang = self.arm.inverse_kinematics(self.arm.positions(idx))
        return ang, self.arm.encode_angles(ang)

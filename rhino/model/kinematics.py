"""Closed-form forward and inverse kinematics of the Rhino (labs 3 and 4).

The arm is a waist joint (alpha1 = +-90 deg) carrying a planar shoulder-elbow
pair (alpha2 = alpha3 = 0), a wrist pitch joint whose axis is offset by a4 from
the forearm (alpha4 = +-90 deg, the z3/z4 offset of lab 3 figure 3.1), and a
wrist roll carrying the gripper (d5). `ArmGeometry.from_table` checks a DH
table has that shape, for any link lengths and either sign of alpha1, alpha4.

Work happens in the arm plane, coordinates (rho, h): rho along x1 (radial),
h up along z0. A direction at DH angle phi in the x1-y1 plane is
(cos phi, s1 sin phi) there, with s1 = sign(alpha1).

Pitch is geometric (manual figure 4.1): the angle between the approach axis
z5 and the downward table normal; 0 = down, 180 = up, positive = tilted away
from the base, in (-90, 270]. Roll is theta5.

Worked example, XR-4 at t = (0, 0, 0, 0, 0): upper arm and forearm horizontal,
gripper pointing down. rho = a2 + a3 + a4 = 46.67, h = d1 - d5 = 9.21.

>>> from rhino.config import load_default_config
>>> g = ArmGeometry.from_table(load_default_config().dh)
>>> p = fk(g, (0.0, 0.0, 0.0, 0.0, 0.0))
>>> [round(v, 6) for v in p.position_cm], round(p.pitch_deg, 6)
([46.67, 0.0, 9.21], 0.0)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from rhino.errors import DHError, OnBaseAxisError, UnreachableError
from rhino.model.dh import DHTable
from rhino.numbers import fixed, short

_DEG = math.pi / 180.0
_RAD = 180.0 / math.pi
# Below this distance (cm) from the waist axis, theta1 is undefined.
AXIS_TOLERANCE_CM = 1e-6
# A planar reach this close to the boundary counts as on it (rounding only).
_REACH_EPS = 1e-12


@dataclass(frozen=True)
class ArmGeometry:
    """The numbers the closed forms need, taken from a checked DH table."""

    s1: float
    s4: float
    a1_cm: float
    d1_cm: float
    a2_cm: float
    a3_cm: float
    a4_cm: float
    d5_cm: float
    offsets_rad: tuple[float, float, float, float, float]
    offsets_deg: tuple[float, float, float, float, float]

    @cached_property
    def constants(self) -> tuple[float, ...]:
        """The IK's numbers in one tuple, made once (one attribute access on the hot path)."""
        a2, a3 = self.a2_cm, self.a3_cm
        o = self.offsets_deg
        return (
            self.s1, self.s4, self.a1_cm, self.d1_cm, a2, a3, self.a4_cm, self.d5_cm,
            a2 * a2 + a3 * a3, 2.0 * a2 * a3, o[0], o[1], o[2], o[3],
        )

    @staticmethod
    def from_table(table: DHTable) -> ArmGeometry:
        """Check the table is a Rhino-shaped arm; DHError says what does not fit."""
        where = table.source
        if table.dof != 5:
            raise DHError(f"{where}: the Rhino model needs 5 joints, the table has {table.dof}")
        for i, row in enumerate(table.rows, start=1):
            if row.joint_type != "revolute":
                raise DHError(f"{where}: joint{i} is {row.joint_type}; the Rhino model needs 5 revolute joints")
        r = table.rows

        def is_angle(value: float, target: float) -> bool:
            return abs((value - target + 180.0) % 360.0 - 180.0) < 1e-9

        def sign_of_right_angle(i: int) -> float:
            alpha = r[i - 1].alpha_deg
            if is_angle(alpha, 90.0):
                return 1.0
            if is_angle(alpha, -90.0):
                return -1.0
            raise DHError(
                f"{where}: cannot solve in closed form: alpha{i} = {short(alpha)} deg, "
                "expected +90 or -90 (a waist and a wrist axis at right angles to the arm plane)"
            )

        s1 = sign_of_right_angle(1)
        s4 = sign_of_right_angle(4)
        for i in (2, 3, 5):
            if not is_angle(r[i - 1].alpha_deg, 0.0):
                raise DHError(
                    f"{where}: cannot solve in closed form: alpha{i} = {short(r[i - 1].alpha_deg)} deg, "
                    "expected 0 (parallel shoulder, elbow and roll axes)"
                )
        for i in (2, 3, 4):
            if abs(r[i - 1].d_cm) > 1e-12:
                raise DHError(
                    f"{where}: cannot solve in closed form: d{i} = {short(r[i - 1].d_cm)} cm offsets the "
                    "arm out of its plane; expected d2 = d3 = d4 = 0"
                )
        if abs(r[4].a_cm) > 1e-12:
            raise DHError(
                f"{where}: cannot solve in closed form: a5 = {short(r[4].a_cm)} cm puts the tool off the "
                "roll axis, so its position would depend on the roll; expected a5 = 0"
            )
        for i in (2, 3):
            if r[i - 1].a_cm <= 0:
                raise DHError(
                    f"{where}: cannot solve in closed form: a{i} = {short(r[i - 1].a_cm)} cm; "
                    "the upper arm and forearm need positive lengths"
                )
        o1, o2, o3, o4, o5 = (row.theta_offset_deg for row in r)
        return ArmGeometry(
            s1=s1,
            s4=s4,
            a1_cm=r[0].a_cm,
            d1_cm=r[0].d_cm,
            a2_cm=r[1].a_cm,
            a3_cm=r[2].a_cm,
            a4_cm=r[3].a_cm,
            d5_cm=r[4].d_cm,
            offsets_rad=(o1 * _DEG, o2 * _DEG, o3 * _DEG, o4 * _DEG, o5 * _DEG),
            offsets_deg=(o1, o2, o3, o4, o5),
        )


class ToolPose(NamedTuple):
    """Tool position in the base frame (cm), pitch and roll (deg).

    A NamedTuple rather than a dataclass: FK is a hot path (10 us budget).
    """

    position_cm: tuple[float, float, float]
    pitch_deg: float
    roll_deg: float


class IKSolution(NamedTuple):
    """One joint solution theta1..theta5 (deg), labeled e.g. "front elbow-up"."""

    angles_deg: tuple[float, float, float, float, float]
    label: str


def _wrap180(angle_deg: float) -> float:
    """Into (-180, 180]."""
    a = math.fmod(angle_deg, 360.0)
    if a <= -180.0:
        a += 360.0
    elif a > 180.0:
        a -= 360.0
    return a


def _wrap_pitch(angle_deg: float) -> float:
    """Into (-90, 270], the lab's range for theta4 and for pitch."""
    a = math.fmod(angle_deg, 360.0)
    if a <= -90.0:
        a += 360.0
    elif a > 270.0:
        a -= 360.0
    return a


def fk(g: ArmGeometry, angles_deg: Sequence[float]) -> ToolPose:
    """Tool position (base frame, cm), pitch and roll for joint angles (deg)."""
    q1, q2, q3, q4, q5 = angles_deg
    o1, o2, o3, o4, _ = g.offsets_rad
    t1 = q1 * _DEG + o1
    p2 = q2 * _DEG + o2
    p23 = p2 + q3 * _DEG + o3
    p234 = p23 + q4 * _DEG + o4
    c2, s2 = math.cos(p2), math.sin(p2)
    c23, s23 = math.cos(p23), math.sin(p23)
    c234, s234 = math.cos(p234), math.sin(p234)
    s1, s4 = g.s1, g.s4
    approach_rho = s4 * s234
    approach_h = -s4 * s1 * c234
    rho = g.a1_cm + g.a2_cm * c2 + g.a3_cm * c23 + g.a4_cm * c234 + g.d5_cm * approach_rho
    h = g.d1_cm + s1 * (g.a2_cm * s2 + g.a3_cm * s23 + g.a4_cm * s234) + g.d5_cm * approach_h
    away = -1.0 if rho < 0.0 else 1.0
    pitch = _wrap_pitch(math.atan2(away * approach_rho, -approach_h) * _RAD)
    return ToolPose((rho * math.cos(t1), rho * math.sin(t1), h), pitch, float(q5))


def _check_target(x_cm: float, y_cm: float, z_cm: float, pitch_deg: float, roll_deg: float) -> float:
    """The target's distance from the waist axis; raises on NaN/inf or on the axis."""
    if not math.isfinite(x_cm + y_cm + z_cm + pitch_deg + roll_deg):
        raise UnreachableError(
            f"target ({short(x_cm)}, {short(y_cm)}, {short(z_cm)}) cm, pitch {short(pitch_deg)}, "
            f"roll {short(roll_deg)} deg "
            "has a value that is not a finite number"
        )
    radial = math.sqrt(x_cm * x_cm + y_cm * y_cm)
    if radial < AXIS_TOLERANCE_CM:
        raise OnBaseAxisError(
            f"target ({short(x_cm)}, {short(y_cm)}) cm lies on the waist axis, where theta1 is undefined; "
            "move it off the axis"
        )
    return radial


def _side_solutions(
    g: ArmGeometry, side: float, radial: float, psi_deg: float, z_cm: float,
    sp: float, cp: float, roll: float, out: list[IKSolution],
) -> float:
    """Append the two elbow solutions of one side (+1 front, -1 back).

    Returns 0 when solved, else the signed shortfall in cm (> 0: beyond reach,
    < 0: too close to the shoulder).

    Elbow-up means the elbow lies above the shoulder-wrist line. In the planar
    (u, v) frame the elbow of branch sign(theta3) = e lies on the clockwise side
    of that line, so the up branch is e = -s1 * sign(u).
    """
    s1, s4, a1, d1, a2, a3, a4, d5, sum_sq, two_a2a3, o1, o2, o3, o4 = g.constants
    # The approach axis is (side * sp, -cp) in (rho, h): tilted away from the base.
    s234 = s4 * side * sp
    c234 = s4 * s1 * cp
    u = side * (radial - d5 * sp) - a4 * c234 - a1
    v = s1 * (z_cm + d5 * cp - s1 * a4 * s234 - d1)
    reach_sq = u * u + v * v
    cos3 = (reach_sq - sum_sq) / two_a2a3
    if cos3 > 1.0 + _REACH_EPS:
        return math.sqrt(reach_sq) - (a2 + a3)
    if cos3 < -1.0 - _REACH_EPS:
        return math.sqrt(reach_sq) - abs(a2 - a3) - 1e-300  # strictly negative
    cos3 = 1.0 if cos3 > 1.0 else (-1.0 if cos3 < -1.0 else cos3)
    base3_deg = math.acos(cos3) * _RAD
    sin3 = math.sqrt(1.0 - cos3 * cos3)
    up = -s1 if u >= -1e-12 else s1
    p234_deg = math.atan2(s234, c234) * _RAD
    atan_uv_deg = math.atan2(v, u) * _RAD
    q1 = (psi_deg if side > 0 else psi_deg + 180.0) - o1
    if not -180.0 < q1 <= 180.0:
        q1 = _wrap180(q1)
    name = "front" if side > 0 else "back"
    for elbow, label in ((up, " elbow-up"), (-up, " elbow-down")):
        p2_deg = atan_uv_deg - math.atan2(a3 * elbow * sin3, a2 + a3 * cos3) * _RAD
        p3_deg = elbow * base3_deg
        # Wrap only when needed: the calls cost more than the comparisons.
        q2 = p2_deg - o2
        if not -180.0 < q2 <= 180.0:
            q2 = _wrap180(q2)
        q3 = p3_deg - o3
        if not -180.0 < q3 <= 180.0:
            q3 = _wrap180(q3)
        q4 = p234_deg - p2_deg - p3_deg - o4
        if not -90.0 < q4 <= 270.0:
            q4 = _wrap_pitch(q4)
        out.append(IKSolution((q1, q2, q3, q4, roll), name + label))
    return 0.0


def ik_solutions(
    g: ArmGeometry, x_cm: float, y_cm: float, z_cm: float, pitch_deg: float, roll_deg: float,
    include_back: bool = True,
) -> tuple[IKSolution, ...]:
    """Every joint solution for a base-frame target, front solutions first.

    Raises OnBaseAxisError on the waist axis and UnreachableError (saying by how
    much) when neither the front nor the back reach can get there. Never NaN.
    `include_back=False` solves the front side only (half the work).
    """
    radial = _check_target(x_cm, y_cm, z_cm, pitch_deg, roll_deg)
    psi_deg = math.atan2(y_cm, x_cm) * _RAD
    pitch = pitch_deg * _DEG
    sp, cp = math.sin(pitch), math.cos(pitch)
    roll = float(roll_deg)
    out: list[IKSolution] = []
    front = _side_solutions(g, 1.0, radial, psi_deg, z_cm, sp, cp, roll, out)
    if include_back or not out:
        back = _side_solutions(g, -1.0, radial, psi_deg, z_cm, sp, cp, roll, out)
    if not out:
        where = f"target ({fixed(x_cm)}, {fixed(y_cm)}, {fixed(z_cm)}) cm at pitch {short(pitch_deg)} deg is "
        beyond = min(front, back)
        if beyond > 0:
            raise UnreachableError(where + f"{fixed(beyond)} cm beyond reach")
        raise UnreachableError(where + f"{fixed(-max(front, back))} cm too close to the shoulder to reach")
    return tuple(out)


# ---------------------------------------------------------------- batched forms


def fk_batch(g: ArmGeometry, angles_deg: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """FK over an (N, 5) array: positions (N, 3) cm, pitch (N,) deg, roll (N,) deg."""
    q = np.asarray(angles_deg, dtype=float)
    if q.ndim != 2 or q.shape[1] != 5:
        raise ValueError(f"expected an (N, 5) array of joint angles, got shape {q.shape}")
    o = g.offsets_rad
    t1 = q[:, 0] * _DEG + o[0]
    p2 = q[:, 1] * _DEG + o[1]
    p23 = p2 + (q[:, 2] * _DEG + o[2])
    p234 = p23 + (q[:, 3] * _DEG + o[3])
    c234, s234 = np.cos(p234), np.sin(p234)
    approach_rho = g.s4 * s234
    approach_h = (-g.s4 * g.s1) * c234
    rho = g.a1_cm + g.a2_cm * np.cos(p2) + g.a3_cm * np.cos(p23) + g.a4_cm * c234
    rho += g.d5_cm * approach_rho
    h = g.s1 * (g.a2_cm * np.sin(p2) + g.a3_cm * np.sin(p23) + g.a4_cm * s234)
    h += g.d1_cm + g.d5_cm * approach_h
    away = np.where(rho < 0.0, -1.0, 1.0)
    pitch = np.arctan2(away * approach_rho, -approach_h) * _RAD
    pitch = np.where(pitch <= -90.0, pitch + 360.0, pitch)
    positions = np.empty((q.shape[0], 3))
    positions[:, 0] = rho * np.cos(t1)
    positions[:, 1] = rho * np.sin(t1)
    positions[:, 2] = h
    return positions, pitch, q[:, 4].copy()


def _wrap180_array(a: np.ndarray) -> np.ndarray:
    return 180.0 - np.mod(180.0 - a, 360.0)


def ik_batch(g: ArmGeometry, targets: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Front elbow-up IK over N base-frame targets (N, 5): x, y, z cm, pitch, roll deg.

    Returns (angles (N, 5) deg, reachable (N,) bool). Rows that cannot be
    reached (or lie on the waist axis) are all zeros and flagged False: no NaN.
    """
    t = np.asarray(targets, dtype=float)
    if t.ndim != 2 or t.shape[1] != 5:
        raise ValueError(f"expected an (N, 5) array of targets x, y, z, pitch, roll; got {t.shape}")
    x, y, z = t[:, 0], t[:, 1], t[:, 2]
    pitch = t[:, 3] * _DEG
    sp, cp = np.sin(pitch), np.cos(pitch)
    s1, s4 = g.s1, g.s4
    a2, a3 = g.a2_cm, g.a3_cm
    o = g.offsets_rad
    radial = np.hypot(x, y)
    s234 = s4 * sp
    c234 = (s4 * s1) * cp
    p234 = np.arctan2(s234, c234)
    wrist_rho = radial - g.d5_cm * sp - g.a4_cm * c234
    wrist_h = z + g.d5_cm * cp - (s1 * g.a4_cm) * s234
    u = wrist_rho - g.a1_cm
    v = s1 * (wrist_h - g.d1_cm)
    cos3 = (u * u + v * v - (a2 * a2 + a3 * a3)) / (2.0 * a2 * a3)
    finite = np.isfinite(t).all(axis=1)
    reachable = (np.abs(cos3) <= 1.0 + _REACH_EPS) & (radial >= AXIS_TOLERANCE_CM) & finite
    cos3 = np.clip(np.where(reachable, cos3, 0.0), -1.0, 1.0)
    # Elbow-up branch sign, as in `ik_solutions`: -s1 * sign(u).
    up = np.where(u >= -1e-12, -s1, s1)
    p3 = up * np.arccos(cos3)
    sin3 = up * np.sqrt(1.0 - cos3 * cos3)
    p2 = np.arctan2(v, u) - np.arctan2(a3 * sin3, a2 + a3 * cos3)
    out = np.empty_like(t)
    out[:, 0] = _wrap180_array((np.arctan2(y, x) - o[0]) * _RAD)
    out[:, 1] = _wrap180_array((p2 - o[1]) * _RAD)
    out[:, 2] = _wrap180_array((p3 - o[2]) * _RAD)
    q4 = np.mod((p234 - p2 - p3 - o[3]) * _RAD + 90.0, 360.0) - 90.0
    out[:, 3] = np.where(q4 <= -90.0, q4 + 360.0, q4)
    out[:, 4] = t[:, 4]
    out[~reachable] = 0.0
    return out, reachable

"""Denavit-Hartenberg tables and the matrices built from them (SH&V chapter 3).

Standard DH: A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i), with
theta_i = q_i + theta_offset_i for a revolute joint. Lengths in cm, angles in deg.

Worked example, a one-link arm of length 2 turned by 90 deg: the tip is at (0, 2, 0).

>>> table = DHTable(rows=(DHRow(a_cm=2.0, alpha_deg=0.0, d_cm=0.0),))
>>> [round(float(v), 9) + 0.0 for v in tool_position_cm(table, [90.0])]
[0.0, 2.0, 0.0]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from rhino.errors import DHError

Matrix4 = npt.NDArray[np.float64]


@dataclass(frozen=True)
class DHRow:
    """One joint's DH parameters. Revolute joints only carry a theta offset."""

    a_cm: float
    alpha_deg: float
    d_cm: float
    theta_offset_deg: float = 0.0
    joint_type: str = "revolute"


@dataclass(frozen=True)
class DHTable:
    rows: tuple[DHRow, ...]
    source: str = "<table>"

    @property
    def dof(self) -> int:
        return len(self.rows)


def link_transform(row: DHRow, q: float) -> Matrix4:
    """A_i for joint variable q (deg for a revolute joint, cm for a prismatic one).

    >>> A = link_transform(DHRow(a_cm=1.0, alpha_deg=90.0, d_cm=3.0), 0.0)
    >>> A[:3, 3].round(9).tolist()
    [1.0, 0.0, 3.0]
    """
    if row.joint_type == "prismatic":
        theta_rad = math.radians(row.theta_offset_deg)
        d_cm = row.d_cm + q
    else:
        theta_rad = math.radians(q + row.theta_offset_deg)
        d_cm = row.d_cm
    alpha_rad = math.radians(row.alpha_deg)
    ct, st = math.cos(theta_rad), math.sin(theta_rad)
    ca, sa = math.cos(alpha_rad), math.sin(alpha_rad)
    return np.array(
        [
            [ct, -st * ca, st * sa, row.a_cm * ct],
            [st, ct * ca, -ct * sa, row.a_cm * st],
            [0.0, sa, ca, d_cm],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _check_length(table: DHTable, q: Sequence[float]) -> None:
    if len(q) != table.dof:
        raise DHError(f"{table.source}: expected {table.dof} joint values, got {len(q)}")


def link_transforms(table: DHTable, q: Sequence[float]) -> list[Matrix4]:
    """Each A_i, i = 1..n."""
    _check_length(table, q)
    return [link_transform(row, float(qi)) for row, qi in zip(table.rows, q, strict=True)]


def chain_transforms(table: DHTable, q: Sequence[float]) -> list[Matrix4]:
    """Every T_0^i, i = 1..n (T_0^n last)."""
    out = []
    current = np.eye(4)
    for a in link_transforms(table, q):
        current = current @ a
        out.append(current)
    return out


def tool_transform(table: DHTable, q: Sequence[float]) -> Matrix4:
    """T_0^n."""
    return chain_transforms(table, q)[-1]


def tool_position_cm(table: DHTable, q: Sequence[float]) -> npt.NDArray[np.float64]:
    """d_n^0, the tool origin in the base frame."""
    return tool_transform(table, q)[:3, 3].copy()


def geometric_jacobian(table: DHTable, q: Sequence[float]) -> npt.NDArray[np.float64]:
    """The 6 x n geometric Jacobian: rows vx, vy, vz (cm/rad), wx, wy, wz.

    Column i is [z_{i-1} x (o_n - o_{i-1}); z_{i-1}] for a revolute joint and
    [z_{i-1}; 0] for a prismatic one (SH&V 4.6).
    """
    transforms = [np.eye(4), *chain_transforms(table, q)]
    o_n = transforms[-1][:3, 3]
    jac = np.zeros((6, table.dof))
    for i, row in enumerate(table.rows):
        z = transforms[i][:3, 2]
        o = transforms[i][:3, 3]
        if row.joint_type == "prismatic":
            jac[:3, i] = z
        else:
            jac[:3, i] = np.cross(z, o_n - o)
            jac[3:, i] = z
    return jac

"""`Arm`: the kinematics of one configured robot, in world and base frames.

A thin class over the pure functions of `rhino.kinematics` and
`rhino.encoders`: it binds a `RobotConfig` (DH table, limits, world offset).

>>> from rhino.config import load_default_config
>>> arm = Arm(load_default_config())
>>> pose = arm.fk([0, 90, -90, 0, 0])   # upper arm up, forearm horizontal, gripper down
>>> [round(v, 2) for v in pose.position_world_cm]
[34.81, 11.0, 32.07]
>>> arm.ik(*pose.position_world_cm, pose.pitch_deg, pose.roll_deg).solution.label
'front elbow-up'
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from rhino.config import RobotConfig
from rhino.encoders import (
    angles_to_counts,
    check_lab_ranges,
    counts_to_angles,
    joint_limit_problems,
)
from rhino.errors import JointLimitError
from rhino.kinematics import ArmGeometry, IKSolution, fk, fk_batch, ik_batch, ik_solutions

PREFERRED_SOLUTION = "front elbow-up"


@dataclass(frozen=True)
class WorldPose:
    """The tool pose in both frames, as `rhino-lab fk` reports it."""

    position_base_cm: tuple[float, float, float]
    position_world_cm: tuple[float, float, float]
    pitch_deg: float
    roll_deg: float
    limit_warnings: tuple[str, ...]


@dataclass(frozen=True)
class IKResult:
    """All solutions for a target, and the chosen one (front elbow-up, within limits).

    `Arm.within_limits` tells which of the other solutions respect the limits.
    """

    solutions: tuple[IKSolution, ...]
    solution: IKSolution


class Arm:
    def __init__(self, config: RobotConfig) -> None:
        self.config = config
        self.geometry = ArmGeometry.from_table(config.dh)
        self._base = config.base_origin_cm

    # ------------------------------------------------------------ frames
    def world_to_base(self, xyz_world_cm: Sequence[float]) -> tuple[float, float, float]:
        bx, by, bz = self._base
        return (xyz_world_cm[0] - bx, xyz_world_cm[1] - by, xyz_world_cm[2] - bz)

    def base_to_world(self, xyz_base_cm: Sequence[float]) -> tuple[float, float, float]:
        bx, by, bz = self._base
        return (xyz_base_cm[0] + bx, xyz_base_cm[1] + by, xyz_base_cm[2] + bz)

    # ---------------------------------------------------------------- FK
    def fk(self, angles_deg: Sequence[float]) -> WorldPose:
        """FK for angles in the lab's input ranges; joint-limit breaches are warnings."""
        check_lab_ranges(angles_deg)
        pose = fk(self.geometry, angles_deg)
        x, y, z = pose.position_cm
        bx, by, bz = self._base
        warnings = () if self.within_limits(angles_deg) else tuple(self.limit_problems(angles_deg))
        return WorldPose(pose.position_cm, (x + bx, y + by, z + bz), pose.pitch_deg, pose.roll_deg, warnings)

    def fk_batch(self, angles_deg: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(N, 5) angles to world positions (N, 3), pitch (N,), roll (N,)."""
        positions, pitch, roll = fk_batch(self.geometry, angles_deg)
        positions += np.asarray(self._base)
        return positions, pitch, roll

    # ---------------------------------------------------------------- IK
    def ik_all(
        self, x_cm: float, y_cm: float, z_cm: float, pitch_deg: float, roll_deg: float
    ) -> tuple[IKSolution, ...]:
        """Every solution for a world-frame target (limits not applied)."""
        bx, by, bz = self._base
        return ik_solutions(self.geometry, x_cm - bx, y_cm - by, z_cm - bz, pitch_deg, roll_deg)

    def ik(
        self, x_cm: float, y_cm: float, z_cm: float, pitch_deg: float, roll_deg: float
    ) -> IKResult:
        """Solve for a world-frame target and choose the front elbow-up solution.

        Raises UnreachableError / OnBaseAxisError, or JointLimitError if the
        front elbow-up solution is outside the joint limits (naming the others
        that are within them).
        """
        bx, by, bz = self._base
        solutions = ik_solutions(self.geometry, x_cm - bx, y_cm - by, z_cm - bz, pitch_deg, roll_deg)
        chosen = solutions[0]
        if chosen.label != PREFERRED_SOLUTION:
            others = ", ".join(s.label for s in solutions)
            raise JointLimitError(
                f"the front solutions cannot reach ({x_cm:g}, {y_cm:g}, {z_cm:g}) cm; only {others} can"
            )
        if not self.within_limits(chosen.angles_deg):
            fine = [s.label for s in solutions if self.within_limits(s.angles_deg)]
            hint = f" (within limits: {', '.join(fine)}; see all solutions)" if fine else ""
            problems = joint_limit_problems(self.config, chosen.angles_deg)
            raise JointLimitError(f"{chosen.label}: " + "; ".join(problems) + hint)
        return IKResult(solutions, chosen)

    def within_limits(self, angles_deg: Sequence[float]) -> bool:
        limits = self.config.limits_deg
        if limits is None:
            return True
        for value, (low, high) in zip(angles_deg, limits, strict=True):
            if value < low or value > high:
                return False
        return True

    def limit_problems(self, angles_deg: Sequence[float]) -> list[str]:
        """Messages naming each joint beyond its limit, and by how much."""
        return joint_limit_problems(self.config, angles_deg)

    def ik_batch(self, targets_world: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Front elbow-up over N world targets (N, 5); returns (angles, reachable)."""
        t = np.array(targets_world, dtype=float)
        if t.ndim == 2 and t.shape[1] == 5:
            t[:, :3] -= np.asarray(self._base)
        return ik_batch(self.geometry, t)

    # ---------------------------------------------------------- encoders
    def counts(self, angles_deg: Sequence[float]) -> dict[str, int]:
        return angles_to_counts(self.config, angles_deg)

    def angles(self, counts: dict[str, float]) -> list[float]:
        return counts_to_angles(self.config, counts)

"""`Arm`: the kinematics of one configured robot, in world and base frames.

A thin class over the pure functions of `rhino.model.kinematics` and
`rhino.model.encoders`: it binds a `RobotConfig` (DH table, limits, world offset).

>>> from rhino.config import load_default_config
>>> arm = Arm(load_default_config())
>>> pose = arm.fk([0, 90, -90, 0, 0])   # upper arm up, forearm horizontal, gripper down
>>> [round(v, 2) for v in pose.position_world_cm]
[34.81, 11.0, 32.07]
>>> arm.ik(*pose.position_world_cm, pose.pitch_deg, pose.roll_deg).solution.label
'front elbow-up'
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from rhino.config import RobotConfig
from rhino.errors import AngleRangeError, DHError, JointLimitError, UnreachableError
from rhino.model.dh import chain_transforms, tool_transform
from rhino.model.encoders import (
    angles_to_counts,
    check_lab_ranges,
    counts_to_angles,
    joint_limit_problems,
    within_limits,
)
from rhino.model.kinematics import ArmGeometry, IKSolution, fk, fk_batch, ik_batch, ik_solutions
from rhino.numbers import ANGLE_DEG, ANGLE_LIMIT_DEG, LENGTH_CM, LENGTH_LIMIT_CM, fixed, short

PREFERRED_SOLUTION = "front elbow-up"


def _in_world(message: str, xyz_world_cm: Sequence[float]) -> str:
    """The kinematics speak in the base frame; the user gave world coordinates."""
    x, y, z = xyz_world_cm
    return re.sub(r"^target \([^)]*\) cm", f"target ({fixed(x)}, {fixed(y)}, {fixed(z)}) cm (world)", message)


@dataclass(frozen=True)
class WorldPose:
    """The tool pose in both frames, as `rhino-lab fk` reports it."""

    position_base_cm: tuple[float, float, float]
    position_world_cm: tuple[float, float, float]
    pitch_deg: float
    roll_deg: float
    limit_warnings: tuple[str, ...]


class IKResult:
    """The chosen solution (front elbow-up, within limits) and, on demand, all of them.

    Immutable. `solutions` is solved when first read: most callers only move to
    the chosen one, and the back solutions are half the work. A slotted class,
    not a dataclass, because IK is a hot path (10 us budget). `Arm.within_limits`
    tells which of the other solutions respect the limits.
    """

    __slots__ = ("_solution", "_geometry", "_target_base", "_solutions")

    def __init__(
        self, solution: IKSolution, geometry: ArmGeometry,
        target_base: tuple[float, float, float, float, float],
    ) -> None:
        self._solution = solution
        self._geometry = geometry
        self._target_base = target_base
        self._solutions: tuple[IKSolution, ...] | None = None

    @property
    def solution(self) -> IKSolution:
        return self._solution

    @property
    def solutions(self) -> tuple[IKSolution, ...]:
        if self._solutions is None:
            self._solutions = ik_solutions(self._geometry, *self._target_base)
        return self._solutions

    def __repr__(self) -> str:
        return f"IKResult(solution={self._solution!r})"


class Arm:
    def __init__(self, config: RobotConfig) -> None:
        self.config = config
        self.geometry = ArmGeometry.from_table(config.dh)
        self._base = config.base_origin_cm
        self._limits = config.limits_deg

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
        """Every solution for a world-frame target (limits not applied).

        Refuses targets below the table (world z < 0) and pitches outside the
        lab's range (-90, 270]; messages give the world coordinates.
        """
        self.check_target(x_cm, y_cm, z_cm, pitch_deg, roll_deg)
        bx, by, bz = self._base
        try:
            return ik_solutions(self.geometry, x_cm - bx, y_cm - by, z_cm - bz, pitch_deg, roll_deg)
        except UnreachableError as exc:
            raise type(exc)(_in_world(str(exc), (x_cm, y_cm, z_cm))) from None

    @staticmethod
    def check_target(
        x_cm: float, y_cm: float, z_cm: float, pitch_deg: float, roll_deg: float = 0.0
    ) -> None:
        """Refuse a target with a coordinate that is not a sensible finite number,
        below the table, or at a pitch outside the lab's range."""
        # Chained comparisons first (IK is a hot path); they are False for NaN too.
        length, angle = LENGTH_LIMIT_CM, ANGLE_LIMIT_DEG
        if not (-length <= x_cm <= length and -length <= y_cm <= length and -length <= z_cm <= length):
            for name, value in (("x", x_cm), ("y", y_cm), ("z", z_cm)):
                if problem := LENGTH_CM.problem(f"target {name}", value):
                    raise UnreachableError(problem)
        if z_cm < 0.0:
            raise UnreachableError(
                f"target z = {short(z_cm)} cm is below the table (the table top is z = 0 in the world frame)"
            )
        if not -90.0 < pitch_deg <= 270.0:
            raise AngleRangeError(
                f"pitch = {short(pitch_deg)} deg is outside the lab's range (-90, 270] deg "
                "(0 = gripper down, 180 = up, positive = tilted away from the base)"
            )
        if not -angle <= roll_deg <= angle:
            raise AngleRangeError(ANGLE_DEG.problem("roll", roll_deg))

    def ik(
        self, x_cm: float, y_cm: float, z_cm: float, pitch_deg: float, roll_deg: float
    ) -> IKResult:
        """Solve for a world-frame target and choose the front elbow-up solution.

        Raises UnreachableError / OnBaseAxisError, or JointLimitError if the
        front elbow-up solution is outside the joint limits (naming the others
        that are within them).
        """
        self.check_target(x_cm, y_cm, z_cm, pitch_deg, roll_deg)
        bx, by, bz = self._base
        target = (x_cm - bx, y_cm - by, z_cm - bz, pitch_deg, roll_deg)
        try:
            solutions = ik_solutions(self.geometry, *target, include_back=False)
        except UnreachableError as exc:
            raise type(exc)(_in_world(str(exc), (x_cm, y_cm, z_cm))) from None
        chosen = solutions[0]
        if chosen.label != PREFERRED_SOLUTION:
            others = ", ".join(s.label for s in solutions)
            raise JointLimitError(
                f"the front solutions cannot reach ({short(x_cm)}, {short(y_cm)}, {short(z_cm)}) cm; "
                f"only {others} can"
            )
        if not self.within_limits(chosen.angles_deg):
            solutions = ik_solutions(self.geometry, *target)
            fine = [s.label for s in solutions if self.within_limits(s.angles_deg)]
            hint = f" (within limits: {', '.join(fine)}; see all solutions)" if fine else ""
            problems = joint_limit_problems(self.config, chosen.angles_deg)
            raise JointLimitError(f"{chosen.label}: " + "; ".join(problems) + hint)
        return IKResult(chosen, self.geometry, target)

    def within_limits(self, angles_deg: Sequence[float]) -> bool:
        return within_limits(self._limits, angles_deg)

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


def frame_origins_world(arm: Arm, angles_deg: Sequence[float]) -> np.ndarray:
    """Origins of frames 0..5 in the world frame (6, 3) cm: base, shoulder, elbow,
    wrist, wrist offset, tool. What an arm drawing connects with lines."""
    points = [np.zeros(3)] + [t[:3, 3] for t in chain_transforms(arm.config.dh, angles_deg)]
    return np.array(points) + np.asarray(arm.config.base_origin_cm)


@dataclass(frozen=True)
class TablePose:
    """Forward kinematics of any DH table: the tool position in both frames.

    FK is a product of matrices, so it works for every table. Pitch and roll as
    the lab defines them (figure 4.1) need a Rhino-shaped arm (`ArmGeometry`);
    for another table they are None and `note` says why.
    """

    position_base_cm: tuple[float, float, float]
    position_world_cm: tuple[float, float, float]
    pitch_deg: float | None
    roll_deg: float | None
    limit_warnings: tuple[str, ...]
    note: str = ""


def table_fk(config: RobotConfig, angles_deg: Sequence[float]) -> TablePose:
    """FK for angles in the lab's input ranges, for any table of the config.

    >>> from rhino.config import load_default_config
    >>> from rhino.model.dh import DHRow, DHTable
    >>> cfg = load_default_config()
    >>> flat = DHTable(tuple(DHRow(a_cm=10.0, alpha_deg=0.0, d_cm=0.0) for _ in range(5)), "flat")
    >>> pose = table_fk(cfg.with_dh(flat), [0, 0, 0, 0, 0])
    >>> [round(v, 6) for v in pose.position_base_cm], pose.pitch_deg
    ([50.0, 0.0, 0.0], None)
    """
    check_lab_ranges(angles_deg)
    warnings = tuple(joint_limit_problems(config, angles_deg))
    try:
        arm = Arm(config)
    except DHError as exc:
        base = tool_transform(config.dh, angles_deg)[:3, 3]
        bx, by, bz = config.base_origin_cm
        x, y, z = (float(v) for v in base)
        note = f"not defined for this table: the lab defines them for a Rhino-shaped arm only; {exc}"
        return TablePose((x, y, z), (x + bx, y + by, z + bz), None, None, warnings, note)
    pose = arm.fk(angles_deg)
    return TablePose(pose.position_base_cm, pose.position_world_cm, pose.pitch_deg, pose.roll_deg, warnings)

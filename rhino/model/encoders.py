"""Joint angles (deg) to encoder counts of motors B..F and back (lab 3).

All encoders read 0 at hard home, where the joint angles are `home_deg`. The
elbow and wrist motors sit on the shoulder link, so their encoders follow sums
of joint angles (lab 3, step 6): for the XR-4,
enc_E = k_E (t2 - t2_home), enc_D = k_D ((t2 + t3) - (t2 + t3)_home), and so on.

Worked example with the shipped XR-4 (k_E = -8.7 counts/deg, t2_home = 125):
t2 = 0 gives enc_E = -8.7 * (0 - 125) = 1087.5, rounded to 1088.

>>> from rhino.config import load_default_config
>>> cfg = load_default_config()
>>> angles_to_counts(cfg, [0.0, 0.0, 0.0, 0.0, 0.0])["E"]
1088
>>> [round(a, 6) for a in counts_to_angles(cfg, {"B": 0, "C": 0, "D": 0, "E": 0, "F": 0})]
[0.0, 125.0, -125.0, 0.0, 0.0]
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from rhino.config.motors import JOINT_MOTORS
from rhino.config.robot import coupling_matrix
from rhino.errors import AngleRangeError, JointLimitError
from rhino.numbers import ANGLE_LIMIT_DEG, fixed, short

if TYPE_CHECKING:
    from rhino.config import RobotConfig


# The lab's input ranges (lab 3, 3.3.1). theta5 (the roll) is free, within the
# ten turns every angle is held to (so counts stay finite numbers).
LAB_RANGES_DEG: tuple[tuple[float, float], ...] = (
    (-180.0, 180.0),
    (-180.0, 180.0),
    (-180.0, 180.0),
    (-90.0, 270.0),
    (-ANGLE_LIMIT_DEG, ANGLE_LIMIT_DEG),
)


@dataclass(frozen=True)
class EncoderModel:
    """counts = K (M theta - M theta_home), theta = M^-1 (counts / K) + theta_home."""

    gain: npt.NDArray[np.float64]  # (5,) counts per deg, B..F
    coupling: npt.NDArray[np.float64]  # (5, 5)
    inverse: npt.NDArray[np.float64]  # (5, 5)
    home_deg: npt.NDArray[np.float64]  # (5,)
    home_sums_deg: npt.NDArray[np.float64]  # (5,) M theta_home


@lru_cache(maxsize=32)
def encoder_model(config: RobotConfig) -> EncoderModel:
    m = coupling_matrix(config.motors)
    home = np.array(config.home_deg, dtype=float)
    return EncoderModel(
        gain=np.array([config.motors[x].counts_per_deg for x in JOINT_MOTORS]),
        coupling=m,
        inverse=np.linalg.inv(m).astype(np.float64, copy=False),
        home_deg=home,
        home_sums_deg=m @ home,
    )


def angles_to_counts(config: RobotConfig, angles_deg: Sequence[float]) -> dict[str, int]:
    """Encoder counts B..F (rounded to whole counts) for joint angles theta1..theta5."""
    model = encoder_model(config)
    raw = model.gain * (model.coupling @ np.asarray(angles_deg, dtype=float) - model.home_sums_deg)
    try:
        return {letter: int(round(float(v))) for letter, v in zip(JOINT_MOTORS, raw, strict=True)}
    except (ValueError, OverflowError):  # NaN or inf: only from angles no check refused
        raise AngleRangeError(
            "joint angles (" + ", ".join(short(float(a)) for a in angles_deg) + ") deg have no encoder "
            "counts: expected finite angles"
        ) from None


def angles_to_counts_batch(config: RobotConfig, angles_deg: npt.ArrayLike) -> npt.NDArray[np.int64]:
    """(N, 5) angles to (N, 5) counts, columns B..F."""
    model = encoder_model(config)
    a = np.asarray(angles_deg, dtype=float)
    raw = (a @ model.coupling.T - model.home_sums_deg) * model.gain
    return np.rint(raw).astype(np.int64)


def counts_to_angles(config: RobotConfig, counts: Mapping[str, float]) -> list[float]:
    """Joint angles theta1..theta5 (deg) for encoder counts of motors B..F."""
    model = encoder_model(config)
    c = np.array([float(counts[x]) for x in JOINT_MOTORS])
    angles = model.inverse @ (c / model.gain + model.home_sums_deg)
    return [float(v) for v in angles]


def _format_range(low: float, high: float) -> str:
    return f"[{short(low)}, {short(high)}]"


def lab_range_problems(angles_deg: Sequence[float]) -> list[str]:
    """Messages for every angle outside the lab's input ranges (empty if none)."""
    problems = []
    for i, (value, bounds) in enumerate(zip(angles_deg, LAB_RANGES_DEG, strict=True)):
        if not math.isfinite(value):
            problems.append(f"theta{i + 1} = {short(value)} is not a finite number")
        elif not bounds[0] <= value <= bounds[1]:
            problems.append(
                f"theta{i + 1} = {short(value)} deg is outside the lab's input range "
                f"{_format_range(*bounds)} deg"
            )
    return problems


def check_lab_ranges(angles_deg: Sequence[float]) -> None:
    """Raise AngleRangeError naming each joint outside the lab's input ranges."""
    if len(angles_deg) != 5:
        raise AngleRangeError(f"expected 5 joint angles theta1..theta5, got {len(angles_deg)}")
    t1, t2, t3, t4, t5 = angles_deg
    # Fast path (FK's hot loop): chained comparisons are False for NaN too.
    if (
        -180.0 <= t1 <= 180.0
        and -180.0 <= t2 <= 180.0
        and -180.0 <= t3 <= 180.0
        and -90.0 <= t4 <= 270.0
        and -ANGLE_LIMIT_DEG <= t5 <= ANGLE_LIMIT_DEG
    ):
        return
    problems = lab_range_problems(angles_deg)
    if problems:
        raise AngleRangeError("; ".join(problems))


@dataclass(frozen=True)
class LimitBreach:
    """A joint (1-based) at `angle_deg`, outside [low_deg, high_deg]."""

    joint: int
    angle_deg: float
    low_deg: float
    high_deg: float

    @property
    def beyond_deg(self) -> float:
        return self.low_deg - self.angle_deg if self.angle_deg < self.low_deg else self.angle_deg - self.high_deg


def within_limits(limits_deg: Sequence[tuple[float, float]] | None, angles_deg: Sequence[float]) -> bool:
    """True when every joint is inside its limits (or there are none): the one check, kept fast.

    >>> within_limits([(-10, 10)] * 5, [0, 0, 0, 0, 10]), within_limits([(-10, 10)] * 5, [0, 0, 11, 0, 0])
    (True, False)
    """
    if limits_deg is None:
        return True
    if len(angles_deg) == 5 == len(limits_deg):
        # Unrolled: IK checks every solution on its 10 us budget, and a generator costs ~2 us.
        t1, t2, t3, t4, t5 = angles_deg
        (l1, h1), (l2, h2), (l3, h3), (l4, h4), (l5, h5) = limits_deg
        return l1 <= t1 <= h1 and l2 <= t2 <= h2 and l3 <= t3 <= h3 and l4 <= t4 <= h4 and l5 <= t5 <= h5
    return all(low <= v <= high for v, (low, high) in zip(angles_deg, limits_deg, strict=True))


def limit_breaches(limits_deg: Sequence[tuple[float, float]] | None, angles_deg: Sequence[float]) -> list[LimitBreach]:
    """Every joint outside its limits (empty if none, or no limits)."""
    if limits_deg is None or within_limits(limits_deg, angles_deg):
        return []
    return [
        LimitBreach(i, value, low, high)
        for i, (value, (low, high)) in enumerate(zip(angles_deg, limits_deg, strict=True), start=1)
        if value < low or value > high
    ]


def joint_limit_problems(config: RobotConfig, angles_deg: Sequence[float]) -> list[str]:
    """Messages for every joint outside the robot's limits (empty if none, or no limits)."""
    return [
        f"theta{b.joint} = {fixed(b.angle_deg)} deg is {fixed(b.beyond_deg)} deg beyond the joint limit "
        f"{_format_range(b.low_deg, b.high_deg)} deg"
        for b in limit_breaches(config.limits_deg, angles_deg)
    ]


def check_joint_limits(config: RobotConfig, angles_deg: Sequence[float]) -> None:
    """Raise JointLimitError naming each joint outside the configured limits."""
    problems = joint_limit_problems(config, angles_deg)
    if problems:
        raise JointLimitError("; ".join(problems))

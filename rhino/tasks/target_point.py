"""A target point from outside (Foxglove's `/rhino/target_point`): move the tool there through IK.

The same solution as a lab 6 click (`rhino.tasks.pick_place`): front
elbow-up, the gripper pointing down (pitch 0 in this project), roll 0; the
same refusals before anything moves: the e-stop, another run on the arm, a
point that is not finite, out of reach or beyond a joint limit.
`start_move_to_point` returns what it did, in words, for the log, and the move.

>>> from rhino.config import load_default_config
>>> from rhino.model.arm import Arm
>>> arm = Arm(load_default_config())
>>> sorted(point_counts(arm, 30.0, 0.0, 10.0))
['B', 'C', 'D', 'E', 'F']
>>> point_counts(arm, 90.0, 0.0, 10.0)
Traceback (most recent call last):
rhino.tasks.target_point.TargetPointError: target point refused: the arm cannot reach (90.00, 0.00, 10.00) cm: target (90.00, 0.00, 10.00) cm (world) at pitch 0 deg is 33.10 cm beyond reach; nothing moved
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import Future

from rhino.errors import RhinoError
from rhino.model.arm import Arm
from rhino.model.encoders import JOINT_MOTORS
from rhino.numbers import fixed
from rhino.tasks.pick_place import PITCH_DOWN_DEG, ROLL_DEG


class TargetPointError(RhinoError):
    """A target point the arm must not (or cannot) go to; nothing moved."""


def _xyz(x_cm: float, y_cm: float, z_cm: float) -> str:
    return f"({fixed(x_cm)}, {fixed(y_cm)}, {fixed(z_cm)}) cm"


def point_counts(arm: Arm, x_cm: float, y_cm: float, z_cm: float) -> dict[str, int]:
    """The joint motors' counts (B..F) that put the tool at the world point, gripper down."""
    for name, value in (("x", x_cm), ("y", y_cm), ("z", z_cm)):
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise TargetPointError(f"target point refused: {name} = {value!r} is not a finite number; nothing moved")
    try:
        angles = arm.ik(x_cm, y_cm, z_cm, PITCH_DOWN_DEG, ROLL_DEG).solution.angles_deg
    except RhinoError as exc:
        raise TargetPointError(
            f"target point refused: the arm cannot reach {_xyz(x_cm, y_cm, z_cm)}: {exc}; nothing moved"
        ) from None
    counts = arm.counts(angles)
    return {m: counts[m] for m in JOINT_MOTORS}


def start_move_to_point(service, x_cm: float, y_cm: float, z_cm: float,
                        busy: Callable[[], str | None] | None = None) -> tuple[str, Future | None]:
    """Send the arm to a world point (a `RobotService`): what was done, or why not, in words
    (for the log), and the move's Future (None when refused), for a caller that waits for it.

    Never raises for a refused point: the refusal is the answer (the caller logs it).
    """
    if service.estopped:
        return "target point refused: the e-stop is on (clear it first); nothing moved", None
    other = busy() if busy is not None else None
    if other:
        return f"target point refused: {other} is running on the arm (stop it or let it finish); nothing moved", None
    try:
        counts = point_counts(service.arm, x_cm, y_cm, z_cm)
    except TargetPointError as exc:
        return str(exc), None
    move = service.move_to(counts)
    return f"target point: moving the tool to {_xyz(x_cm, y_cm, z_cm)} (world, gripper down)", move

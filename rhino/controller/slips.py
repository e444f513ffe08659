"""What the controller's replies say of the arm itself: a slip, and a grip that closed on nothing.

Only what a real host can know is used (no simulator truth): a motor whose
counts stopped short of the target, or that the controller reports stalled
(Mark IV codes 1xx), has slipped against something, so its counts no longer
match the arm until a hard home re-zeroes them (lab 1, step 7). A grip whose
fingers ran all the way to the closed counts met nothing between them (on a
peg they stop short); the simulator speaks the same protocol.

>>> slip_message({"D": 0}, {"D": -40})
'motor D slipped against an obstacle at 0 counts (target -40): the counts no longer match the arm; hard home (H) to re-zero'
>>> slip_message({"E": 730, "D": -372}, {})
'motors E, D slipped against an obstacle (E at 730 counts; D at -372 counts): the counts no longer match the arm; hard home (H) to re-zero'
"""

from __future__ import annotations

from collections.abc import Mapping

from rhino.config.robot import GripperConfig

# What follows a slip, in every message that reports one (the app's hard-home key is H).
HARD_HOME_HINT = "the counts no longer match the arm; hard home (H) to re-zero"
# Fingers within this fraction of the gripper's travel from its closed counts met each other.
CLOSED_FRACTION = 0.1


def slip_message(reached: Mapping[str, int], targets: Mapping[str, int]) -> str:
    """Which motors slipped, where they stopped (and were sent), and what follows."""
    motors = list(reached)
    if len(motors) == 1:
        m = motors[0]
        aim = f" (target {targets[m]})" if m in targets else ""
        return f"motor {m} slipped against an obstacle at {reached[m]} counts{aim}: {HARD_HOME_HINT}"
    where = "; ".join(
        f"{m} at {reached[m]} counts" + (f", target {targets[m]}" if m in targets else "") for m in motors
    )
    return f"motors {', '.join(motors)} slipped against an obstacle ({where}): {HARD_HOME_HINT}"


def grip_missed(gripper: GripperConfig, counts: int) -> str | None:
    """Why a grip that ended at `counts` closed on nothing, or None when it stopped on something.

    >>> from rhino.config import load_default_config
    >>> g = load_default_config().gripper  # open 0, closed 50; on a peg it stops near 38
    >>> grip_missed(g, 38) is None
    True
    >>> grip_missed(g, 50)
    'the grip closed on nothing: the fingers closed fully (motor A at 50 counts, closed is 50)'
    """
    span = abs(gripper.closed_counts - gripper.open_counts) or 1
    if abs(counts - gripper.closed_counts) > CLOSED_FRACTION * span:
        return None
    return (f"the grip closed on nothing: the fingers closed fully "
            f"(motor {gripper.motor} at {counts} counts, closed is {gripper.closed_counts})")


def gripper_holds(gripper: GripperConfig, counts: int) -> bool:
    """Whether a gripper at `counts` holds something: its fingers stopped part-way, neither
    open nor closed fully (on nothing they meet at the closed counts, `grip_missed`).

    >>> from rhino.config import load_default_config
    >>> g = load_default_config().gripper  # open 0, closed 50; on a peg it stops near 38
    >>> gripper_holds(g, 38), gripper_holds(g, 50), gripper_holds(g, 0)
    (True, False, False)
    """
    span = abs(gripper.closed_counts - gripper.open_counts) or 1
    near_open = abs(counts - gripper.open_counts) <= CLOSED_FRACTION * span
    return not near_open and grip_missed(gripper, counts) is None

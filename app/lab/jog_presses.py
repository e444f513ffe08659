"""Jog presses: how far each may go (the joint limits) and how the presses in a burst add up.

Plain functions (no textual). The pendant sends one jog at a time (app/lab/robot_link.py); the
presses meanwhile wait, summed (`merge_press`), up to `JOG_BACKLOG_S` of motion still to do
(`backlog_room`), and each is cut at a joint limit (`jog_within_limits`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from rhino.config import RobotConfig
from rhino.controller.base import limit_problems
from rhino.model.encoders import JOINT_MOTORS, counts_to_angles, limit_breaches


def jog_within_limits(config: RobotConfig, current: Mapping[str, int], motor: str, counts: int) -> tuple[int, str]:
    """The part of a jog that stays inside the joint limits, and what stopped it ("" if nothing).

    A jog that would cross a limit goes to the limit instead of being refused whole (a held key
    near a limit). From outside the limits the jog is left as asked: the controller allows a
    move back in.

    >>> from rhino.config import load_default_config
    >>> cfg = load_default_config()
    >>> near = dict.fromkeys("ABCDEF", 0) | {"F": 650}  # theta1 = 148 deg
    >>> jog_within_limits(cfg, near, "F", 10)
    (10, '')
    >>> allowed, note = jog_within_limits(cfg, near, "F", 360); allowed, note
    (54, 'jog F +360: stopped at theta1 limit 160 deg')
    >>> jog_within_limits(cfg, near | {"F": near["F"] + allowed}, "F", 10)
    (0, 'jog F +10: at theta1 limit 160 deg, nothing sent')
    """
    if not limit_problems(config, current, {motor: current[motor] + counts}):
        return counts, ""
    if limit_problems(config, current, {motor: current[motor]}):
        return counts, ""  # already outside: the controller decides (a move back in is allowed)
    sign, inside, outside = (1 if counts > 0 else -1), 0, abs(counts)
    while outside - inside > 1:  # the counts inside the limits are an interval: bisect its end
        mid = (inside + outside) // 2
        if limit_problems(config, current, {motor: current[motor] + sign * mid}):
            outside = mid
        else:
            inside = mid
    allowed = sign * inside
    where = f"the end of motor {motor}'s travel"
    if motor in JOINT_MOTORS and config.limits_deg is not None:
        target = {m: current[m] for m in JOINT_MOTORS} | {motor: current[motor] + counts}
        breaches = limit_breaches(config.limits_deg, counts_to_angles(config, target))
        if breaches:
            b = breaches[0]
            where = f"theta{b.joint} limit {b.high_deg if b.angle_deg > b.high_deg else b.low_deg:g} deg"
    if allowed == 0:
        return 0, f"jog {motor} {counts:+d}: at {where}, nothing sent"
    return allowed, f"jog {motor} {counts:+d}: stopped at {where}"


# Pressed motion still to do (the running jog's rest and the presses waiting) is kept to what
# the motor runs in this long: a key's auto-repeat (30 a second, 300 counts/s at 10 a press)
# outruns every motor (120..260 counts/s), so the arm moves while it is held and stops within
# this of its release; a student's taps (10 a second at most: 100 counts/s) never reach it.
JOG_BACKLOG_S = 0.5


def motor_speed_counts_per_s(config: RobotConfig, motor: str) -> float:
    """The motor's speed in the configuration (the gripper's for its motor).

    >>> from rhino.config import load_default_config
    >>> cfg = load_default_config()
    >>> motor_speed_counts_per_s(cfg, "F"), motor_speed_counts_per_s(cfg, "A")
    (130.0, 200.0)
    """
    if motor == config.gripper.motor:
        return config.gripper.speed_counts_per_s
    return config.motors[motor].speed_counts_per_s


def jog_backlog_counts(config: RobotConfig, motor: str) -> int:
    """The most pressed motion of `motor` that may be still to do: JOG_BACKLOG_S of its speed.

    >>> from rhino.config import load_default_config
    >>> jog_backlog_counts(load_default_config(), "F")  # 0.5 s at 130 counts/s
    65
    """
    return int(JOG_BACKLOG_S * motor_speed_counts_per_s(config, motor))


def merge_press(waiting: Sequence[tuple[str, int]], motor: str, counts: int) -> list[tuple[str, int]]:
    """The presses waiting with one more: summed into the last when it jogs the same motor
    (a burst becomes one motion), else queued after it; a sum of 0 waits no more.

    >>> merge_press([("F", -30)], "F", -10)
    [('F', -40)]
    >>> merge_press([("F", -30)], "E", 10)
    [('F', -30), ('E', 10)]
    >>> merge_press([("F", 10)], "F", -10)
    []
    """
    out = list(waiting)
    if out and out[-1][0] == motor:
        counts += out.pop()[1]
    if counts:
        out.append((motor, counts))
    return out


def backlog_room(config: RobotConfig, outstanding: Mapping[str, int], motor: str, counts: int) -> int:
    """The part of a press of `motor` that fits in the backlog, given the counts still to do
    of each motor (`outstanding`, magnitudes): the backlog is JOG_BACKLOG_S of motion in all.

    >>> from rhino.config import load_default_config
    >>> cfg = load_default_config()
    >>> backlog_room(cfg, {"F": 40}, "F", -10), backlog_room(cfg, {"F": 60}, "F", -10)
    (-10, -5)
    >>> backlog_room(cfg, {"F": 65}, "F", 10)
    0
    """
    used_s = sum(abs(n) / motor_speed_counts_per_s(config, m) for m, n in outstanding.items())
    room = int(max(0.0, JOG_BACKLOG_S - used_s) * motor_speed_counts_per_s(config, motor) + 1e-9)
    return counts if abs(counts) <= room else (room if counts > 0 else -room)


def move_time_s(config: RobotConfig, counts_from: Mapping[str, int], counts_to: Mapping[str, int]) -> float:
    """How long a move takes at the motors' speeds (they run at once: the slowest one's time).

    >>> from rhino.config import load_default_config
    >>> move_time_s(load_default_config(), {"F": 0, "E": 0}, {"F": 65, "E": -26})  # F: 65 at 130/s
    0.5
    """
    return max((abs(counts_to[m] - counts_from[m]) / motor_speed_counts_per_s(config, m)
                for m in counts_to if m in counts_from), default=0.0)


def offset_pose(pose: Sequence[float], axis: str, amount: float) -> tuple[float, ...]:
    """A world pose (x, y, z cm, pitch, roll deg) moved `amount` along x, y or z, or pitched.

    >>> offset_pose((20.0, 10.0, 15.0, -90.0, 0.0), "z", -1.0)
    (20.0, 10.0, 14.0, -90.0, 0.0)
    >>> offset_pose((20.0, 10.0, 15.0, -90.0, 0.0), "pitch", 5.0)
    (20.0, 10.0, 15.0, -85.0, 0.0)
    """
    index = {"x": 0, "y": 1, "z": 2}.get(axis, 3)
    out = list(pose)
    out[index] += amount
    return tuple(out)

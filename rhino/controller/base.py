"""The one `Controller` interface, its status, and the joint-limit guard.

Counts are config counts (the units of `counts_per_deg`) for motors A..F,
whatever the wire uses. Moves block until done, stalled or stopped; `stop()`
may be called from another thread and halts every motor at the next command
slot.

>>> from rhino.config import load_default_config
>>> cfg = load_default_config()
>>> limit_problems(cfg, {"E": 0, "B": 0, "C": 0, "D": 0, "F": 0}, {"E": -200})
['motor E (shoulder) to -200 counts: theta2 = 147.99 deg is 12.99 deg beyond the joint limit [-35, 135] deg']
"""

from __future__ import annotations

import abc
import contextlib
import threading
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, TypeVar

from rhino.config import MOTOR_LETTERS, RobotConfig
from rhino.controller.errors import ProtocolError, Timeout
from rhino.errors import RhinoError
from rhino.model.encoders import JOINT_MOTORS, counts_to_angles, limit_breaches

if TYPE_CHECKING:
    from rhino.controller.line import SerialLine
    from rhino.sim.simulator import Simulator

T = TypeVar("T")
E = TypeVar("E", bound=Exception)

# No Rhino motor travels this far (the XR-4's waist: ~1200 counts a turn). A target
# or a reading beyond it is a typo or a garbled line, not a place to go.
MAX_COUNTS = 100_000

# Which joint each motor's encoder is read as, for messages (the joint it drives last).
_JOINT_NAMES = {1: "theta1", 2: "theta2", 3: "theta3", 4: "theta4", 5: "theta5"}


@dataclass(frozen=True)
class ControllerStatus:
    """What the controller reports. `limit_switches[m]` is True when m's switch is closed."""

    counts: dict[str, int]
    moving: tuple[str, ...] = ()
    stalled: tuple[str, ...] = ()
    limit_switches: dict[str, bool] = field(default_factory=dict)
    error: str | None = None

    def to_json(self) -> dict:
        return {
            "counts": {m: int(self.counts[m]) for m in MOTOR_LETTERS},
            "moving": list(self.moving),
            "stalled": list(self.stalled),
            "limit_switches": {m: bool(self.limit_switches.get(m, False)) for m in MOTOR_LETTERS},
            "error": self.error,
        }


def limit_problems(config: RobotConfig, current: Mapping[str, int], targets: Mapping[str, int]) -> list[str]:
    """Messages for targets that would take a joint beyond its limit (empty if none).

    Motors not in `targets` stay at `current`; the elbow and wrist encoders
    follow sums of joints, so the check is on all five angles together.
    """
    problems = []
    g = config.gripper
    low, high = sorted((g.open_counts, g.closed_counts))
    if g.motor in targets and not low <= targets[g.motor] <= high:
        problems.append(
            f"motor {g.motor} (gripper) to {targets[g.motor]} counts is beyond its travel [{low}, {high}] counts"
        )
    if config.limits_deg is None or not any(m in targets for m in JOINT_MOTORS):
        return problems
    counts = {m: targets.get(m, current[m]) for m in JOINT_MOTORS}
    angles = counts_to_angles(config, counts)
    before = counts_to_angles(config, {m: current[m] for m in JOINT_MOTORS})
    moved = [m for m in JOINT_MOTORS if m in targets]
    for b in limit_breaches(config.limits_deg, angles):
        joint, value = b.joint, b.angle_deg
        # Name the motor that drives this joint (its encoder's last joint), else one that moved it.
        drivers = [m for m in moved if max(config.motors[m].follows) == joint]
        culprits = drivers or [m for m in moved if joint in config.motors[m].follows] or moved
        m = culprits[0]
        if abs(before[joint - 1] - value) < 1e-9 and not (b.low_deg <= before[joint - 1] <= b.high_deg):
            continue  # already out there and not made worse: a move back in stays allowed
        problems.append(
            f"motor {m} ({config.motors[m].drives}) to {counts[m]} counts: "
            f"{_JOINT_NAMES[joint]} = {value:.2f} deg is {b.beyond_deg:.2f} deg beyond the joint limit "
            f"[{b.low_deg:g}, {b.high_deg:g}] deg"
        )
    return problems


def check_motor_letters(targets: Mapping[str, int]) -> None:
    for m, n in targets.items():
        if m not in MOTOR_LETTERS:
            raise RhinoError(f'unknown motor "{m}": expected one of A, B, C, D, E, F')
        if isinstance(n, bool) or not isinstance(n, int):
            raise RhinoError(f"motor {m}: expected a whole number of counts, got {n!r}")
        if abs(n) > MAX_COUNTS:
            raise RhinoError(
                f"refused, nothing sent: motor {m} to {n} counts is beyond any motor's travel "
                f"(at most {MAX_COUNTS} counts either way)"
            )


class Controller(abc.ABC):
    """A Rhino controller on a serial line (Mark III or Mark IV)."""

    protocol: str = ""
    # Whether the controller reports positions (Mark IV) or the host counts the
    # steps it sent since it connected (Mark III: no read-back of positions).
    reports_counts: bool = True
    # The line to the controller: each subclass opens its own on the port.
    line: SerialLine

    def __init__(self, port, config: RobotConfig) -> None:
        self.port = port
        self.config = config
        self.lock = threading.RLock()
        self.stop_requested = threading.Event()
        self.fault_log: list[str] = []
        self.last_error: str | None = None
        # What the last exchanges showed, for a display that must not wait for a move.
        self.known_counts: dict[str, int] = {m: 0 for m in MOTOR_LETTERS}
        self.known_moving: tuple[str, ...] = ()
        self.known_stalled: tuple[str, ...] = ()

    @property
    def simulator(self) -> Simulator | None:
        """The `rhino.sim.Simulator` behind a `rhinosim://` port, else None."""
        return getattr(self.port, "simulator", None)

    def note_fault(self, message: str) -> None:
        """Every fault seen on the line is logged, recovered or not."""
        self.fault_log.append(message)

    def exchange_with_retries(self, exchange: Callable[[], T], tries: int) -> T:
        """Run one query exchange up to `tries` times: a garbled or late answer is
        logged, the line resynchronised and the query asked again. Only for
        exchanges that are safe to repeat (queries, absolute targets)."""
        last: Exception | None = None
        for _ in range(max(1, tries)):
            try:
                return exchange()
            except (ProtocolError, Timeout) as exc:
                self.note_fault(str(exc))
                last = exc
                self.line.resync()
        assert last is not None
        raise last

    def failed(self, exc: E) -> E:
        """An action failed: its reason is the status's error until an action succeeds."""
        self.last_error = str(exc)
        return exc

    @contextlib.contextmanager
    def action(self) -> Iterator[None]:
        """One action at a time; its failure becomes the status's error, success clears it."""
        with self.lock:
            self.stop_requested.clear()
            try:
                yield
            except RhinoError as exc:
                self.last_error = str(exc)
                raise
            self.last_error = None

    @abc.abstractmethod
    def connect(self) -> None:
        """Reset or greet the controller; raises if it does not answer."""

    def reconnect(self) -> None:
        """Open the same port again after a DeviceLost and greet the controller.

        A Mark III host keeps its counts; if the line was lost mid-move they may
        be off, so hard home before trusting them.
        """
        from rhino.controller.line import SerialLine
        from rhino.controller.ports import open_port

        url = getattr(self.port, "port", None)
        if not url:
            raise RhinoError("this controller's port has no name to reopen")
        self.close()
        listener = self.line.on_exchange  # whoever records the commands keeps doing so
        self.port = open_port(url, self.protocol, self.config)
        self.line = SerialLine(self.port, self.config.controller.reply_timeout_s)
        self.line.on_exchange = listener
        self.greet()

    def greet(self) -> None:
        """The exchange that proves a controller answers (after connect or a reconnect)."""
        self.connect()

    def close(self) -> None:
        try:
            self.port.close()
        except Exception:  # noqa: BLE001 - a lost port may fail to close; it is gone anyway
            pass

    @abc.abstractmethod
    def read_counts(self) -> dict[str, int]:
        """Counts of motors A..F."""

    @abc.abstractmethod
    def move_to(self, targets: Mapping[str, int]) -> None:
        """Move some or all motors to absolute counts; blocks until done.

        Raises LimitRefused (nothing sent), MotorStalled, ProtocolError, Timeout, DeviceLost.
        """

    def jog(self, motor: str, counts: int) -> None:
        """Move one motor by `counts` from where it is."""
        check_motor_letters({motor: counts})
        current = self.read_counts()
        self.move_to({motor: current[motor] + counts})

    def grip(self) -> None:
        """Close the gripper (stopping on a peg is success)."""
        self._gripper(self.config.gripper.closed_counts)

    def ungrip(self) -> None:
        self._gripper(self.config.gripper.open_counts)

    @abc.abstractmethod
    def _gripper(self, counts: int) -> None: ...

    @abc.abstractmethod
    def hard_home(self) -> None:
        """Find every limit switch (E, D, B, C, F, A) and zero the counts there."""

    def soft_home(self) -> None:
        """Every motor to 0 counts (the true home only if nothing slipped)."""
        self.move_to({m: 0 for m in MOTOR_LETTERS})

    @abc.abstractmethod
    def stop(self) -> None:
        """Halt every motor now (at the next command slot if a move is running)."""

    @abc.abstractmethod
    def status(self) -> ControllerStatus: ...

    def snapshot(self) -> ControllerStatus:
        """The status as last seen, without touching the line (safe during a move)."""
        return ControllerStatus(
            counts=dict(self.known_counts),
            moving=self.known_moving,
            stalled=self.known_stalled,
            limit_switches={},
            error=self.last_error,
        )

    def guard(self, targets: Mapping[str, int]) -> None:
        """Refuse, before anything is sent, targets beyond the joint limits."""
        check_motor_letters(targets)
        from rhino.controller.errors import LimitRefused

        problems = limit_problems(self.config, self.read_counts(), targets)
        if problems:
            raise LimitRefused("refused, nothing sent: " + "; ".join(problems))

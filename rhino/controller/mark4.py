"""The Mark IV driver: absolute targets, the controller counts and homes itself.

Only read commands answer, so every action is proved by reading back:
`TH` (take control from the teach pendant; harmless when repeated) goes
before each action, each `PD` destination is checked with `PW` (and sent
again if it did not take: `PD` is absolute, so that is safe; `PR` is never
used), a start (`MC`, `MS`, `HH`, `GC`, `GO`) is checked by `SS` bit 7 or
by the positions, the wait polls `SS` bit 7 (the bit, not the whole byte),
and after every action the error stack is drained when `SS` bit 6 is set.
Counts on the wire are `mark4_count_scale` x config counts.

>>> import serial, rhino.sim
>>> from rhino.config import load_default_config
>>> port = serial.serial_for_url("rhinosim://?protocol=mark4&clock=fast", timeout=0.5)
>>> arm = Mark4Controller(port, load_default_config()); arm.connect()
>>> arm.move_to({"E": 200, "D": -150}); arm.read_counts()["E"], arm.read_counts()["D"]
(200, -150)
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from rhino.config import MOTOR_LETTERS, RobotConfig
from rhino.controller.base import MAX_COUNTS, Controller, ControllerStatus
from rhino.controller.errors import ControllerError, MotorStalled, ProtocolError, Stopped, Timeout
from rhino.controller.line import SerialLine
from rhino.controller.mark4_protocol import (
    ERROR_STACK_DEPTH,
    HARD_HOME_FAILED,
    LINE_CODES,
    SS_BUSY,
    SS_ERROR,
    SWITCH_NOT_FOUND_BASE,
    SWITCH_STUCK_BASE,
    WIRE_LIMIT_COUNTS,
    bitmask_letters,
    command,
    describe_errors,
    parse_bitmask,
    parse_decimal,
    per_motor,
    stalled_motors,
)
from rhino.controller.slips import slip_message

# Line time allowed for homing (the arm may have far to go at a few hundred counts/s).
_HOMING_LINE_S = 120.0
_ARM = ("B", "C", "D", "E", "F")


class Mark4Controller(Controller):
    protocol = "mark4"

    def __init__(self, port, config: RobotConfig) -> None:
        super().__init__(port, config)
        self.line = SerialLine(port, config.controller.reply_timeout_s)
        self.scale = config.controller.mark4_count_scale
        self.stalled: set[str] = set()
        speeds = [config.motors[m].speed_counts_per_s for m in config.motors]
        self.slowest_counts_per_s = min([*speeds, config.gripper.speed_counts_per_s])

    @property
    def _tries(self) -> int:
        return self.config.controller.query_retries + 1

    # ------------------------------------------------------------ exchanges
    def _query(self, cmd: bytes, parse: Callable[[bytes, bytes], int] = parse_decimal) -> int:
        return self.exchange_with_retries(lambda: parse(self.line.exchange_line(cmd), cmd), self._tries)

    def _send(self, cmd: bytes) -> None:
        """A command that answers nothing (the caller proves it took by reading back)."""
        self.line.send(cmd)

    def _take_control(self) -> None:
        self._send(command("TH"))

    def _status_byte(self) -> int:
        return self._query(command("SS"), parse_bitmask)

    def _position(self, m: str) -> int:
        counts = int(round(self._query(command("PA", m), self._parse_position) / self.scale))
        self.known_counts[m] = counts
        return counts

    def _parse_position(self, raw: bytes, sent: bytes) -> int:
        """A position of valid form but beyond any travel is a garbled answer (and is asked again)."""
        value = parse_decimal(raw, sent)
        if abs(value) > min(MAX_COUNTS * self.scale, WIRE_LIMIT_COUNTS):
            raise ProtocolError(
                f"the answer to {sent!r} is {value}, beyond any motor's travel "
                f"({WIRE_LIMIT_COUNTS} at most)",
                raw,
            )
        return value

    def _moving(self) -> tuple[str, ...]:
        mask = self._query(command("SA"), parse_bitmask)
        self.known_moving = tuple(m for m in bitmask_letters(mask) if m in MOTOR_LETTERS)
        return self.known_moving

    def _drain_errors(self, status: int | None = None) -> list[int]:
        """Every code on the error stack (none if `SS` bit 6 is clear), last pushed first."""
        status = self._status_byte() if status is None else status
        codes: list[int] = []
        if not status & SS_ERROR:
            return codes
        for _ in range(ERROR_STACK_DEPTH + 1):
            code = self._query(command("SE"))
            if code == 0:
                break
            codes.append(code)
        return codes

    def _check_errors(self, what: str) -> None:
        """After an action: stalls and a failed hard home are raised; codes a garbled line
        left (already recovered by the read-back) and others are logged."""
        codes = self._drain_errors()
        if not codes:
            return
        stalled = stalled_motors(codes)
        switch_codes = (SWITCH_NOT_FOUND_BASE, SWITCH_STUCK_BASE)
        homing = HARD_HOME_FAILED in codes or any((per_motor(c) or (0,))[0] in switch_codes for c in codes)
        if stalled:
            self.stalled.update(m for m in stalled if m in MOTOR_LETTERS)
            self.known_stalled = tuple(sorted(self.stalled))
            prefix = "" if homing else f"{what}: "
            raise MotorStalled(stalled, prefix + describe_errors(codes))
        if homing:
            raise ControllerError(describe_errors(codes))
        self.note_fault(f"{what}: the controller reported {describe_errors(codes)}")

    def _refused(self, what: str) -> ControllerError:
        """An action the read-back shows did not take: say so with the controller's codes."""
        codes = [c for c in self._drain_errors() if c not in LINE_CODES]
        why = f": {describe_errors(codes)}" if codes else " (no error code on its stack)"
        return ControllerError(f"the controller did not take {what} after {self._tries} tries{why}")

    def _set_destination(self, m: str, wire: int) -> None:
        """`PD` and its `PW` read-back; sent again (with `TH`) until the two agree."""
        cmd = command("PD", m, wire)
        for attempt in range(self._tries):
            if attempt:
                self._take_control()
            self._send(cmd)
            got = self._query(command("PW", m), self._parse_position)
            if got == wire:
                return
            self.note_fault(f"{cmd!r} did not take (PW,{m} reads {got}): sent again")
        raise self._refused(repr(cmd))

    def _start_verified(self, cmds: list[bytes], started: Callable[[], bool]) -> None:
        """Send the start commands until `SS` bit 7 or `started()` shows they took."""
        for attempt in range(self._tries):
            if attempt:
                self._take_control()
            self._stopped_if_asked()
            for c in cmds:
                self._send(c)
            self._stopped_if_asked()  # an e-stop's `MA` may have come between: not "did not start"
            if self._status_byte() & SS_BUSY or started():
                return
            self.note_fault(f"{b' '.join(cmds)!r} did not start anything: sent again")
        raise self._refused(" ".join(repr(c) for c in cmds))

    # ------------------------------------------------------------ interface
    def connect(self) -> None:
        with self.action():
            # End any half line a previous session left, drop what is waiting (a banner,
            # a late answer), prove a controller answers, then take control.
            self.line.write(b"\r")
            self.line.discard_input()
            status = self._status_byte()
            self._take_control()
            stale = self._drain_errors(status)
            if stale:
                self.note_fault(f"errors left on the controller's stack at connect: {describe_errors(stale)}")

    def read_counts(self) -> dict[str, int]:
        with self.lock:
            return {m: self._position(m) for m in MOTOR_LETTERS}

    def status(self) -> ControllerStatus:
        with self.lock:
            counts = self.read_counts()
            moving = self._moving()
            open_mask = self._query(command("RL"), parse_bitmask)
            codes = self._drain_errors()
            device_error = describe_errors(codes) if codes else None
            return ControllerStatus(
                counts=counts,
                moving=moving,
                stalled=tuple(sorted(self.stalled)),
                limit_switches={m: not (open_mask >> i & 1) for i, m in enumerate(MOTOR_LETTERS)},
                error=self.last_error or device_error,
            )

    def move_to(self, targets: Mapping[str, int]) -> None:
        with self.action():
            self.guard(targets)
            self._go(targets)

    def soft_home(self) -> None:
        """Every motor to 0 counts with `PD` and `MC`, as MarkCommander does (`HG` needs a hard home)."""
        self.move_to({m: 0 for m in MOTOR_LETTERS})

    def _start_commands(self, targets: Mapping[str, int]) -> list[bytes]:
        # MC moves B-F together (XR-3 mode); one motor alone, or the gripper port A, is started by MS.
        arm = [m for m in targets if m in _ARM]
        cmds = [command("MC")] if len(arm) > 1 else [command("MS", m) for m in arm]
        return cmds + ([command("MS", "A")] if "A" in targets else [])

    def _gripper(self, counts: int) -> None:
        with self.action():
            g = self.config.gripper
            self.guard({g.motor: counts})
            self.stalled.discard(g.motor)
            close = counts == g.closed_counts
            self._take_control()
            self._start_verified(
                [command("GC" if close else "GO")],
                lambda: self._query(command("GS")) == int(close),
            )
            self._wait(abs(g.closed_counts - g.open_counts) / g.speed_counts_per_s)
            self._check_errors("gripper")

    def hard_home(self) -> None:
        with self.action():
            self._take_control()
            # Done already (nothing to move) when every arm switch reads closed at 0 counts.
            self._start_verified(
                [command("HH")], lambda: self._at_switches() and all(self._position(m) == 0 for m in _ARM)
            )
            self._wait(_HOMING_LINE_S)
            self._check_errors("hard home")
            if not self._at_switches():
                raise ControllerError("hard home ended with a limit switch open and no error code")
            self.stalled.clear()
            self.known_stalled = ()
            self.read_counts()

    def _at_switches(self) -> bool:
        open_mask = self._query(command("RL"), parse_bitmask)
        return not any(open_mask >> MOTOR_LETTERS.index(m) & 1 for m in _ARM)

    def stop(self) -> None:
        self.stop_requested.set()
        if self.lock.acquire(blocking=False):
            try:
                self._halt()
                self.stop_requested.clear()
            finally:
                self.lock.release()
            return
        # A move (or a status poll) holds the controller: `MA` goes out now (it answers
        # nothing, so it may come between any two writes), not when the move next looks;
        # the move's loop then halts again, proves nothing moves and ends with Stopped.
        self.line.interject(command("MA"))

    def _halt(self) -> None:
        """`MA` until `SS` says nothing moves (it answers nothing itself)."""
        for _ in range(self._tries):
            self._send(command("MA"))
            if not self._status_byte() & SS_BUSY:
                return
        raise Timeout("the motors still move after every stop command", b"")

    # ------------------------------------------------------------ motion
    def _go(self, targets: Mapping[str, int]) -> None:
        current = self.read_counts()
        for m in targets:
            self.stalled.discard(m)
        longest = max((abs(t - current[m]) for m, t in targets.items()), default=0)
        self._take_control()
        for m, t in targets.items():
            self._set_destination(m, t * self.scale)

        def started() -> bool:
            now = {m: self._position(m) for m in targets}
            return any(now[m] != current[m] for m in targets) or all(
                abs(now[m] - t) <= 1 for m, t in targets.items()
            )

        self._start_verified(self._start_commands(targets), started)
        self._wait(longest / self.slowest_counts_per_s)
        reported: MotorStalled | None = None
        try:
            self._check_errors("move")
        except MotorStalled as exc:
            reported = exc
        reached = self.read_counts()
        short = tuple(m for m, t in targets.items() if abs(reached[m] - t) > 1)
        self.known_stalled = tuple(sorted(self.stalled | set(short)))
        said = f" (the controller reports {str(reported).removeprefix('move: ')})" if reported else ""
        if short:
            self.stalled.update(short)
            raise MotorStalled(short, slip_message({m: reached[m] for m in short}, targets) + said)
        if reported is not None:
            # Reported stalled yet at the target (it slipped its last counts): still off the arm.
            slipped = {m: reached[m] for m in reported.motors if m in reached}
            if slipped:
                raise MotorStalled(tuple(slipped), slip_message(slipped, targets) + said)
            raise reported

    def _stopped_if_asked(self) -> None:
        """After `stop()` from another thread: halt, prove it, raise Stopped."""
        if self.stop_requested.is_set():
            self._halt()
            self.stop_requested.clear()
            raise Stopped("stopped: every motor halted where it was")

    def _wait(self, expected_s: float) -> None:
        """Poll `SS` until bit 7 clears; raises Stopped after `stop()`. Bounded by line time."""
        budget_s = self.line.line_time_s + 3 * expected_s + 5.0
        while True:
            self._stopped_if_asked()
            if not self._status_byte() & SS_BUSY:
                # Idle because an e-stop's `MA` came between two polls: a stop, not a stall.
                self._stopped_if_asked()
                self.known_moving = ()
                return
            for m in self._moving():  # keeps `snapshot()` live for a display
                self._position(m)
            if self.line.line_time_s > budget_s:
                raise Timeout(f"the motors are still moving after {budget_s:.0f} s of polling", b"")

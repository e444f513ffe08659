"""The Mark IV driver: absolute targets, the controller counts and homes itself.

Every command the driver sends is idempotent (`PD` absolute targets, start,
stop, grip, home), so after a garbled or missing answer it may be sent again;
`PR` (relative) is never retried. Counts on the wire are
`mark4_count_scale` x config counts.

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
    STALL_BASE,
    bitmask_letters,
    command,
    error_text,
    parse_bitmask,
    parse_decimal,
)

# Line time allowed for homing (the arm may have far to go at a few hundred counts/s).
_HOMING_LINE_S = 120.0


class Mark4Controller(Controller):
    protocol = "mark4"

    def __init__(self, port, config: RobotConfig) -> None:
        super().__init__(port, config)
        self.line = SerialLine(port, config.controller.reply_timeout_s)
        self.scale = config.controller.mark4_count_scale
        self.stalled: set[str] = set()
        speeds = [config.motors[m].speed_counts_per_s for m in config.motors]
        self.slowest_counts_per_s = min([*speeds, config.gripper.speed_counts_per_s])

    # ------------------------------------------------------------ exchanges
    def _exchange(self, cmd: bytes, parse: Callable[[bytes, bytes], int], retry: bool) -> int:
        tries = self.config.controller.query_retries + 1 if retry else 1
        return self.exchange_with_retries(lambda: parse(self.line.exchange_line(cmd), cmd), tries)

    def _query(self, cmd: bytes, parse: Callable[[bytes, bytes], int] = parse_decimal) -> int:
        return self._exchange(cmd, parse, retry=True)

    def _act(self, cmd: bytes) -> None:
        """An idempotent action; its answer must be 0."""
        code = self._exchange(cmd, parse_decimal, retry=not cmd.startswith(b"PR"))
        if code != 0:
            raise ControllerError(f"the controller refused {cmd!r}: {error_text(code)} (code {code})")

    def _position(self, m: str) -> int:
        counts = int(round(self._query(command("PA", m), self._parse_position) / self.scale))
        self.known_counts[m] = counts
        return counts

    def _parse_position(self, raw: bytes, sent: bytes) -> int:
        """A position of valid form but beyond any travel is a garbled answer (and is asked again)."""
        value = parse_decimal(raw, sent)
        if abs(value) > MAX_COUNTS * self.scale:
            raise ProtocolError(
                f"the answer to {sent!r} is {value}, beyond any motor's travel "
                f"({MAX_COUNTS * self.scale} at most)",
                raw,
            )
        return value

    def _moving(self) -> tuple[str, ...]:
        self.known_moving = bitmask_letters(self._query(command("SA"), parse_bitmask))
        return self.known_moving

    # ------------------------------------------------------------ interface
    def connect(self) -> None:
        with self.action():
            # End any half line a previous session left; a stale answer is retried away.
            self.line.write(b"\r")
            self.line.discard_input()
            self._query(command("SE"))

    def read_counts(self) -> dict[str, int]:
        with self.lock:
            return {m: self._position(m) for m in MOTOR_LETTERS}

    def status(self) -> ControllerStatus:
        with self.lock:
            counts = self.read_counts()
            moving = self._moving()
            open_mask = self._query(command("RL"), parse_bitmask)
            code = self._query(command("SE"))
            device_error = error_text(code) if code not in (0, 3) else None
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
            self._go(targets, lambda: self._start(targets))

    def _start(self, targets: Mapping[str, int]) -> None:
        for m, t in targets.items():
            self._act(command("PD", m, t * self.scale))
        # One motor: start just that one (`MS`), so a target left on another stays put.
        self._act(command("MS", next(iter(targets))) if len(targets) == 1 else command("MI"))

    def _gripper(self, counts: int) -> None:
        with self.action():
            g = self.config.gripper
            self.guard({g.motor: counts})
            self.stalled.discard(g.motor)
            self._act(command("GC" if counts == g.closed_counts else "GO"))
            self._wait(abs(g.closed_counts - g.open_counts) / g.speed_counts_per_s)

    def hard_home(self) -> None:
        with self.action():
            self._act(command("HH"))
            self._wait(_HOMING_LINE_S)
            code = self._query(command("SE"))
            if STALL_BASE <= code < STALL_BASE + 6:
                m = MOTOR_LETTERS[code - STALL_BASE]
                raise MotorStalled((m,), f"hard home: motor {m} stalled before its limit switch")
            self.stalled.clear()

    def soft_home(self) -> None:
        with self.action():
            self._go({m: 0 for m in MOTOR_LETTERS}, lambda: self._act(command("HG")))

    def stop(self) -> None:
        self.stop_requested.set()
        if self.lock.acquire(blocking=False):
            try:
                self._act(command("MA"))
                self.stop_requested.clear()
            finally:
                self.lock.release()

    # ------------------------------------------------------------ motion
    def _go(self, targets: Mapping[str, int], start: Callable[[], object]) -> None:
        current = self.read_counts()
        for m in targets:
            self.stalled.discard(m)
        longest = max((abs(t - current[m]) for m, t in targets.items()), default=0)
        start()
        self._wait(longest / self.slowest_counts_per_s)
        reached = self.read_counts()
        short = tuple(m for m, t in targets.items() if abs(reached[m] - t) > 1)
        self.known_stalled = tuple(sorted(self.stalled | set(short)))
        if short:
            self.stalled.update(short)
            names = ", ".join(f"{m} at {reached[m]} (target {targets[m]})" for m in short)
            raise MotorStalled(short, f"motor {names} counts stalled short of the target (a collision?)")

    def _wait(self, expected_s: float) -> None:
        """Poll SA until nothing moves; raises Stopped after `stop()`. Bounded by line time."""
        budget_s = self.line.line_time_s + 3 * expected_s + 5.0
        while True:
            if self.stop_requested.is_set():
                self._act(command("MA"))
                self.stop_requested.clear()
                raise Stopped("stopped: every motor halted where it was")
            moving = self._moving()
            if not moving:
                return
            for m in moving:  # keeps `snapshot()` live for a display
                self._position(m)
            if self.line.line_time_s > budget_s:
                raise Timeout(f"the motors are still moving after {budget_s:.0f} s of polling", b"")

"""The Mark III driver: relative moves in chunks, the host keeps the counts.

The UIUC code's way: a move is sent as relative chunks of at most 95 counts;
after each chunk the host polls `m?` until no steps are left. A chunk that
stops progressing for `stall_line_s` of line time is a stall. Queries are
retried after a bad answer; a move never is (a relative move sent twice moves
twice): a chunk the controller did not take is reported, not repeated.

After `connect()` the host's counts are 0, so start at hard home (lab 1).

Worked example against the simulator on its virtual clock:

>>> import serial, rhino.sim
>>> from rhino.config import load_default_config
>>> port = serial.serial_for_url("rhinosim://?protocol=mark3&clock=fast", timeout=0.5)
>>> arm = Mark3Controller(port, load_default_config()); arm.connect()
>>> arm.move_to({"F": 150}); arm.read_counts()["F"]
150
>>> round(port.simulator.ground_truth().true_angles_deg[0], 1)
34.1
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from rhino.config import MOTOR_LETTERS, RobotConfig
from rhino.controller.base import Controller, ControllerStatus
from rhino.controller.errors import ControllerError, MotorStalled, ProtocolError, Stopped
from rhino.controller.line import SerialLine
from rhino.controller.mark3_protocol import (
    RESET,
    SWITCH_GROUPS,
    move_command,
    parse_steps,
    parse_switches,
    split_chunks,
    steps_query,
    switch_query,
)

HARD_HOME_ORDER = ("E", "D", "B", "C", "F", "A")
# A chunk is "not taken" only if it could not have finished this fast even at 1.5x speed.
_SPEED_MARGIN = 1.5
# ...and is sent again only if it could not have finished even at 3x speed.
_PROOF_MARGIN = 3.0
# A stall also needs this many polls without progress (a single slow answer is not one).
_STALL_POLLS = 8


@dataclass
class _Motion:
    chunks: deque
    base: int
    chunk: int = 0
    fresh: bool = False
    last: int = 0
    sent_real_s: float = 0.0
    sent_line_s: float = 0.0
    idle_line_s: float = 0.0
    idle_polls: int = 0
    resends: int = 0


class Mark3Controller(Controller):
    protocol = "mark3"
    reports_counts = False

    def __init__(self, port, config: RobotConfig) -> None:
        super().__init__(port, config)
        c = config.controller
        self.line = SerialLine(port, c.reply_timeout_s)
        self.counts = self.known_counts  # the host's counts are the live ones
        self.stalled: set[str] = set()
        self.max_chunk = min(c.chunk_max_counts, 95)
        speeds = {m: config.motors[m].speed_counts_per_s for m in config.motors}
        speeds[config.gripper.motor] = config.gripper.speed_counts_per_s
        self.speeds = speeds

    # ------------------------------------------------------------ queries
    def _query(self, command: bytes, parse: Callable[[bytes], object]):
        return self.exchange_with_retries(
            lambda: parse(self.line.exchange_fixed(command, 1)), self.config.controller.query_retries + 1
        )

    def _steps(self, motor: str) -> int:
        return self._query(steps_query(motor), lambda raw: parse_steps(raw, motor))

    def _switches(self) -> dict[str, bool]:
        """Open (True) or closed for A..F."""
        out: dict[str, bool] = {}
        for group in SWITCH_GROUPS:
            out.update(self._query(switch_query(group), lambda raw, g=group: parse_switches(raw, g)))
        return {m: out[m] for m in MOTOR_LETTERS}

    def _switch_open(self, motor: str) -> bool:
        """Believed only when `switch_confirm_reads` reads in a row agree."""
        group = "J" if motor in SWITCH_GROUPS["J"] else "I"
        need = self.config.controller.switch_confirm_reads
        reads: list[bool] = []
        for _ in range(need * 4):
            reads.append(self._query(switch_query(group), lambda raw: parse_switches(raw, group))[motor])
            if len(reads) >= need and len(set(reads[-need:])) == 1:
                return reads[-1]
        raise ProtocolError(f"the limit switch of motor {motor} reads {reads}: it does not settle")

    # ------------------------------------------------------------ interface
    def connect(self) -> None:
        """Reset the controller; the host's counts start at 0 (the arm at hard home)."""
        self.greet()
        self.counts.update({m: 0 for m in MOTOR_LETTERS})

    def greet(self) -> None:
        with self.action():
            self.line.send(RESET)
            self._steps("A")  # proves something answers like a Mark III

    def read_counts(self) -> dict[str, int]:
        return dict(self.counts)

    def poll_steps(self) -> dict[str, int]:
        """Steps still to go of all six motors (one `m?` each): the polling loop's unit."""
        with self.lock:
            return {m: self._steps(m) for m in MOTOR_LETTERS}

    def status(self) -> ControllerStatus:
        with self.lock:
            moving = tuple(m for m in MOTOR_LETTERS if self._steps(m) > 0 and m not in self.stalled)
            switches = self._switches()
            return ControllerStatus(
                counts=dict(self.counts),
                moving=moving,
                stalled=tuple(sorted(self.stalled)),
                limit_switches={m: not is_open for m, is_open in switches.items()},
                error=self.last_error,
            )

    def move_to(self, targets: Mapping[str, int]) -> None:
        with self.action():
            self.guard(targets)
            self._run({m: t - self.counts[m] for m, t in targets.items()})

    def _gripper(self, counts: int) -> None:
        with self.action():
            self.guard({self.config.gripper.motor: counts})
            m = self.config.gripper.motor
            # Closing on a peg stops the fingers: that "stall" is the grip.
            self._run({m: counts - self.counts[m]}, stall_ok={m})

    def stop(self) -> None:
        self.stop_requested.set()
        if self.lock.acquire(blocking=False):
            try:
                self.line.send(RESET)  # nothing of ours is running: Q halts whatever is
                self.stop_requested.clear()
            finally:
                self.lock.release()

    def hard_home(self) -> None:
        with self.action():
            for m in HARD_HOME_ORDER:
                self._home_motor(m)
                self.counts[m] = 0
                self.stalled.discard(m)

    # ------------------------------------------------------------ motion
    def _run(self, deltas: Mapping[str, int], stall_ok: frozenset | set = frozenset()) -> None:
        active = {
            m: _Motion(deque(split_chunks(d, self.max_chunk)), self.counts[m]) for m, d in deltas.items() if d
        }
        for m in active:
            self.stalled.discard(m)
        stalled_now: list[str] = []
        try:
            self._drive(active, stalled_now, stall_ok)
        finally:
            self.known_moving = ()
            self.known_stalled = tuple(sorted(self.stalled | set(stalled_now)))
        if stalled_now:
            self.stalled.update(stalled_now)
            names = ", ".join(f"{m} at {self.counts[m]}" for m in stalled_now)
            message = f"motor {names} counts stalled short of the target (a collision?)"
            raise self.failed(MotorStalled(tuple(stalled_now), message))

    def _drive(self, active: dict, stalled_now: list[str], stall_ok) -> None:
        while active:
            self.known_moving = tuple(sorted(active))
            if self.stop_requested.is_set():
                self._halt(active)
                self.stop_requested.clear()
                raise Stopped("stopped: every motor halted where it was")
            for m, mo in list(active.items()):
                if mo.chunk == 0:
                    if not mo.chunks:
                        del active[m]
                        continue
                    self._send_chunk(m, mo, mo.chunks.popleft())
            for m, mo in list(active.items()):
                if self.stop_requested.is_set():
                    break
                outcome = self._poll(m, mo, active)
                if outcome == "stalled":
                    del active[m]
                    if m not in stall_ok:
                        stalled_now.append(m)

    def _send_move(self, m: str, n: int) -> None:
        # The extra CR ends the line even if the first one was spoiled: then the
        # poll that follows stands alone and shows the move was not taken.
        self.line.send(move_command(m, n) + b"\r")

    def _send_chunk(self, m: str, mo: _Motion, n: int) -> None:
        self._send_move(m, n)
        mo.chunk, mo.fresh, mo.last = n, True, abs(n)
        mo.sent_real_s, mo.sent_line_s = time.monotonic(), self.line.elapsed_s
        mo.idle_line_s, mo.idle_polls = self.line.elapsed_s, 0

    def _poll(self, m: str, mo: _Motion, active: dict) -> str:
        r = self._steps(m)
        n = abs(mo.chunk)
        sign = 1 if mo.chunk > 0 else -1
        if r > mo.last:
            self._halt(active)
            raise self._fault(ProtocolError(f"motor {m} reports {r} steps to go, more than the {mo.last} before", bytes([r + 32])))
        if mo.fresh:
            mo.fresh = False
            elapsed = max(time.monotonic() - mo.sent_real_s, self.line.elapsed_s - mo.sent_line_s)
            if r == 0 and n / (self.speeds[m] * _SPEED_MARGIN) > elapsed:
                sent = move_command(m, mo.chunk)
                proof = n / (self.speeds[m] * _PROOF_MARGIN) > elapsed
                if proof and mo.resends < self.config.controller.query_retries:
                    # Not a blind re-send: the chunk could not have run in so short a time.
                    self.note_fault(f"motor {m} did not take the move {sent!r}; sent again")
                    mo.resends += 1
                    self._send_chunk(m, mo, mo.chunk)
                    return "moving"
                self._halt({k: v for k, v in active.items() if k != m})
                raise self._fault(
                    ProtocolError(
                        f"motor {m} did not take the move {sent!r} (it reports 0 steps to go at once); "
                        "not re-sent",
                        b" ",
                    )
                )
        self.counts[m] = mo.base + sign * (n - r)
        if r < mo.last:
            mo.last, mo.idle_line_s, mo.idle_polls = r, self.line.elapsed_s, 0
        else:
            mo.idle_polls += 1
        if r == 0:
            mo.base += mo.chunk
            mo.chunk = 0
            return "done"
        stalled = self.line.elapsed_s - mo.idle_line_s >= self.config.controller.stall_line_s
        if stalled and mo.idle_polls >= _STALL_POLLS:
            self._cancel_stalled(m, r, sign)
            mo.chunks.clear()
            return "stalled"
        return "moving"

    def _fault(self, exc: ControllerError) -> ControllerError:
        self.note_fault(str(exc))
        return self.failed(exc)

    def _settle(self, m: str) -> None:
        for _ in range(200):
            if self._steps(m) == 0:
                return
        raise self.failed(ControllerError(f"motor {m} does not settle after a stop"))

    def _cancel_stalled(self, m: str, r: int, sign: int) -> None:
        """Empty a stalled motor's steps to go by sending their opposite (the Mark III's only way).

        A stalled motor's steps to go stand still, so an unchanged reading after
        the counter-move proves it was not taken; only then is a fresh one sent.
        """
        for _ in range(self.config.controller.query_retries + 1):
            self._send_move(m, -sign * r)
            now = self._steps(m)
            if now != r:
                self._settle(m)
                return
            self.note_fault(f"motor {m} did not take the counter-move {move_command(m, -sign * r)!r}")
        raise self.failed(ControllerError(f"motor {m} does not take a stop"))

    def _halt(self, active: Mapping[str, _Motion]) -> None:
        """Stop every motor in flight where it was when last asked; counts stay exact.

        The counter-move takes the motor back to where it was at the reading.
        A few steps to go are simply let run (a counter-move that small cannot
        be told taken from not taken).
        """
        for m, mo in active.items():
            if mo.chunk == 0:
                continue
            sign = 1 if mo.chunk > 0 else -1
            n = abs(mo.chunk)
            for _ in range(self.config.controller.query_retries + 1):
                r = self._steps(m)
                self.counts[m] = mo.base + sign * (n - r)
                if r < 8:
                    self._settle(m)
                    self.counts[m] = mo.base + mo.chunk
                    break
                self._send_move(m, -sign * r)
                after = self._steps(m)
                if after <= max(3, r // 2):
                    self._settle(m)
                    break
                self.note_fault(f"motor {m} did not take the stop {move_command(m, -sign * r)!r}; asking again")
            else:
                raise self.failed(ControllerError(f"motor {m} does not take a stop"))
            mo.chunk = 0
            mo.chunks.clear()

    # ------------------------------------------------------------ hard home
    def _home_motor(self, m: str) -> None:
        if self._switch_open(m):
            limit = self._search_span(m)
            legs = [-self.counts[m]] if 0 < abs(self.counts[m]) <= limit else []
            amplitude, searched, direction = 100, 0, 1
            while searched < limit:
                legs.append(direction * amplitude)
                searched += amplitude
                direction, amplitude = -direction, amplitude * 2
            for leg in legs:
                if self._search_leg(m, leg):
                    break
            else:
                raise ControllerError(
                    f"hard home: the limit switch of motor {m} was not found within {limit} counts"
                )
            if self._switch_open(m):  # coasted past a narrow switch: come back onto it
                self._step_until(m, -1 if leg > 0 else 1, want_open=False)
        # Inside the switch's closed band: find both edges, settle in the middle.
        self._step_until(m, -1, want_open=True)
        low = self.counts[m] + 1
        self._step_until(m, +1, want_open=False)
        self._step_until(m, +1, want_open=True)
        high = self.counts[m] - 1
        self._run({m: (low + high) // 2 - self.counts[m]})

    def _search_span(self, m: str) -> int:
        """How far to look for a switch: the joint's travel in counts, at most `home_search_counts`.

        The counts are not trusted before hard home, so the joint limits cannot be
        applied to the search itself; bounding it by the travel keeps it sane.
        """
        cap = self.config.controller.home_search_counts
        g = self.config.gripper
        if m == g.motor:
            return min(cap, abs(g.closed_counts - g.open_counts) + 20)
        motor = self.config.motors[m]
        limits = self.config.limits_deg
        travel_deg = 360.0 if limits is None else limits[max(motor.follows) - 1][1] - limits[max(motor.follows) - 1][0]
        return min(cap, int(travel_deg * abs(motor.counts_per_deg)))

    def _step_until(self, m: str, step: int, want_open: bool) -> None:
        for _ in range(100):
            self._run({m: step})
            if self._switch_open(m) == want_open:
                return
        state = "open" if want_open else "closed"
        raise ControllerError(f"hard home: the limit switch of motor {m} does not read {state} as expected")

    def _search_leg(self, m: str, leg: int) -> bool:
        for n in split_chunks(leg, self.max_chunk):
            mo = _Motion(deque(), self.counts[m])
            self._send_chunk(m, mo, n)
            while mo.chunk:
                if self.stop_requested.is_set():
                    self._halt({m: mo})
                    self.stop_requested.clear()
                    raise Stopped(f"stopped: hard home interrupted at motor {m}")
                if not self._switch_open(m):
                    self._halt({m: mo})
                    return True
                if self._poll(m, mo, {m: mo}) == "stalled":
                    raise MotorStalled((m,), f"hard home: motor {m} stalled while looking for its switch")
        return not self._switch_open(m)

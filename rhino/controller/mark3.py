"""The Mark III driver: streamed relative moves, the host keeps the counts.

The UIUC host code's way (rhino_ammove): the controller holds up to 95
steps to go per motor; each pass the host asks every moving motor `m?` and
tops its steps to go back up, so the motor never stops between commands.
Unlike that code, a top-up is only sent when it is big enough that the next
reading can tell it was taken (the steps to go rise) from lost on the line:
a Mark III never answers a move, and a relative move sent twice moves
twice. A top-up that could not have run in the time that passed but is not
seen is sent again (only then); one that cannot be judged stops the move
with an error rather than guess.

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

import functools
import time
from collections.abc import Callable, Mapping

from rhino.config import MOTOR_LETTERS, RobotConfig
from rhino.controller.base import ControllerStatus, T
from rhino.controller.errors import ControllerError, MotorStalled, ProtocolError, Stopped
from rhino.controller.line import SerialLine
from rhino.controller.mark3_homing import Mark3Homing
from rhino.controller.mark3_motion import Motion, least_top_up, top_up_counts
from rhino.controller.mark3_protocol import (
    REPLY_OFFSET,
    RESET,
    SWITCH_GROUPS,
    move_command,
    parse_steps,
    parse_switches,
    steps_query,
    switch_query,
)
from rhino.controller.slips import slip_message

# The UIUC code's warm-up: it asks these motors after opening and is connected when C answers.
_WARM_UP = ("A", "B", "C")
# A top-up is judged not taken only if it could not have run this fast even at 1.5x speed...
_SPEED_MARGIN = 1.5
# ...and is sent again only if it could not have run even at 3x speed.
_PROOF_MARGIN = 3.0
# A stall also needs this many polls without progress (a single slow answer is not one).
_STALL_POLLS = 8


class Mark3Controller(Mark3Homing):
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
        # Steps sent and not yet seen run out (set under the line's lock): a `Q` then would
        # lose them from the host's counts, so only a stop with none in flight sends one.
        self.moves_in_flight = False

    # ------------------------------------------------------------ queries
    def _query(self, command: bytes, parse: Callable[[bytes], T]) -> T:
        return self.exchange_with_retries(
            lambda: parse(self.line.exchange_fixed(command, 1)), self.config.controller.query_retries + 1
        )

    def _steps(self, motor: str) -> int:
        return self._query(steps_query(motor), lambda raw: parse_steps(raw, motor))

    def _switches(self) -> dict[str, bool]:
        """Open (True) or closed for A..F."""
        out: dict[str, bool] = {}
        for group in SWITCH_GROUPS:
            out.update(self._query(switch_query(group), functools.partial(parse_switches, group=group)))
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
        """`Q`, drop whatever came back, then the UIUC warm-up inquiries (A, B, C)."""
        with self.action():
            self.line.send(RESET)
            self.line.discard_input()
            for m in _WARM_UP:
                self._steps(m)  # proves something answers like a Mark III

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
            return
        # A poll, or an action between two moves, holds the controller: with nothing in
        # flight `Q` (which answers nothing) goes out now. A move in flight is halted by its
        # own loop at its next slot (counter-moves keep the counts exact), then `Stopped`.
        with self.line.lock:
            if not self.moves_in_flight:
                self.line.interject(RESET)

    # ------------------------------------------------------------ motion
    def _run(self, deltas: Mapping[str, int], stall_ok: frozenset[str] | set[str] = frozenset()) -> None:
        active = {m: Motion.of(d, self.counts[m]) for m, d in deltas.items() if d}
        targets = {m: self.counts[m] + d for m, d in deltas.items()}
        for m in active:
            self.stalled.discard(m)
        stalled_now: list[str] = []
        try:
            self._drive(active, stalled_now, stall_ok)
        finally:
            self.moves_in_flight = False  # every motor done, stalled or halted
            self.known_moving = ()
            self.known_stalled = tuple(sorted(self.stalled | set(stalled_now)))
        if stalled_now:
            self.stalled.update(stalled_now)
            message = slip_message({m: self.counts[m] for m in stalled_now}, targets)
            raise self.failed(MotorStalled(tuple(stalled_now), message))

    def _drive(self, active: dict[str, Motion], stalled_now: list[str], stall_ok) -> None:
        """Passes over the moving motors, as rhino_ammove: read, judge, top up."""
        pass_s = 0.0
        while active:
            self.known_moving = tuple(sorted(active))
            if self.stop_requested.is_set():
                self._halt(active)
                self.stop_requested.clear()
                raise Stopped("stopped: every motor halted where it was")
            started_real_s, started_line_s = time.monotonic(), self.line.elapsed_s
            for m, mo in list(active.items()):
                if self.stop_requested.is_set():
                    break
                outcome = self._pass(m, mo, active, self._least_top_up(m, pass_s))
                if outcome == "done":
                    del active[m]
                elif outcome == "stalled":
                    del active[m]
                    if m not in stall_ok:
                        stalled_now.append(m)
            pass_s = max(time.monotonic() - started_real_s, self.line.elapsed_s - started_line_s)

    def _least_top_up(self, m: str, pass_s: float) -> int:
        """The smallest top-up that a reading one pass (`pass_s`) later can tell from a lost one.

        Twice what the motor could run in a pass at the judging margin; with many
        motors in a slow pass that nears the chunk, and top-ups come only when the
        steps to go run low.
        """
        could_run = int(2 * _SPEED_MARGIN * self.speeds[m] * pass_s) + 1
        return min(max(least_top_up(self.max_chunk), could_run), max(1, self.max_chunk - 8))

    def _pass(self, m: str, mo: Motion, active: dict[str, Motion], least: int) -> str:
        """One motor's turn in a pass: read its steps to go, judge the last top-up, send the next."""
        r = self._read(m, mo, active)
        if r == 0 and mo.unsent == 0:
            return "done"
        stalled = self.line.elapsed_s - mo.idle_line_s >= self.config.controller.stall_line_s
        if r > 0 and stalled and mo.idle_polls >= _STALL_POLLS:
            self._cancel_stalled(m, r, mo.sign)
            mo.finish(r)
            return "stalled"
        counts = top_up_counts(r, mo.unsent, self.max_chunk, least)
        if counts:
            self._send_top_up(m, mo, counts, r)
        return "moving"

    def _read(self, m: str, mo: Motion, active: Mapping[str, Motion], halting: bool = False) -> int:
        """Steps to go of `m`, with the last top-up judged and the host's counts updated."""
        r = self._steps(m)
        if r > mo.most_steps_possible():
            if not halting:
                self._halt({k: v for k, v in active.items() if k != m})
            raise self._fault(
                ProtocolError(f"motor {m} reports {r} steps to go, more than it was given", bytes([r + REPLY_OFFSET]))
            )
        if mo.pending:
            self._judge(m, mo, r, active, halting)
        before = self.counts[m]
        self.counts[m] = mo.counts_at(r)
        if self.counts[m] != before or mo.fresh:
            mo.fresh = False
            mo.idle_line_s, mo.idle_polls = self.line.elapsed_s, 0
        else:
            mo.idle_polls += 1
        mo.last = r
        return r

    def _judge(self, m: str, mo: Motion, r: int, active: Mapping[str, Motion], halting: bool) -> None:
        """Was the last top-up taken? Its steps to go rose, or it could have run by now: yes."""
        if r > mo.pending_from:
            mo.take()
            return
        elapsed = max(time.monotonic() - mo.sent_real_s, self.line.elapsed_s - mo.sent_line_s)
        if mo.pending / (self.speeds[m] * _SPEED_MARGIN) <= elapsed:
            mo.take()
            return
        sent = move_command(m, mo.sign * mo.pending)
        proof = mo.pending / (self.speeds[m] * _PROOF_MARGIN) > elapsed
        if halting or (proof and mo.resends < self.config.controller.query_retries):
            # Not a blind re-send: the top-up could not have run in so short a time.
            self.note_fault(f"motor {m} did not take the move {sent!r}" + ("" if halting else "; sent again"))
            mo.resends += 1
            mo.drop_pending()
            return
        self._halt({k: v for k, v in active.items() if k != m})
        raise self._fault(
            ProtocolError(
                f"motor {m} did not take the move {sent!r} (its steps to go did not rise); not re-sent",
                bytes([r + REPLY_OFFSET]),
            )
        )

    def _send_move(self, m: str, n: int) -> None:
        # The extra CR ends the line even if the first one was spoiled: then the
        # inquiry that follows stands alone and shows the move was not taken.
        # (The UIUC hosts' `m?` + CR shows a Mark III answers nothing to a bare CR.)
        with self.line.lock:
            self.moves_in_flight = True
            self.line.send(move_command(m, n) + b"\r")

    def _send_top_up(self, m: str, mo: Motion, counts: int, r: int) -> None:
        self._send_move(m, mo.sign * counts)
        mo.send(counts, r, time.monotonic(), self.line.elapsed_s)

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

    def _halt(self, active: Mapping[str, Motion]) -> None:
        """Stop every motor in flight where it was when last asked; counts stay exact.

        The counter-move takes the motor back to where it was at the reading.
        A few steps to go are simply let run (a counter-move that small cannot
        be told taken from not taken).
        """
        for m, mo in active.items():
            if mo.done:
                continue
            for _ in range(self.config.controller.query_retries + 1):
                r = self._read(m, mo, active, halting=True)
                if r < 8:
                    self._settle(m)
                    mo.finish(0)
                    self.counts[m] = mo.counts_at(0)
                    break
                self._send_move(m, -mo.sign * r)
                after = self._steps(m)
                if after <= max(3, r // 2):
                    self._settle(m)
                    mo.finish(r)
                    break
                self.note_fault(f"motor {m} did not take the stop {move_command(m, -mo.sign * r)!r}; asking again")
            else:
                raise self.failed(ControllerError(f"motor {m} does not take a stop"))

"""The simulated Mark IV controller's firmware, byte for byte as host programs see it.

Commands are two letters (either case), `,`-separated parameters, then CR.
Only the read commands answer (MarkCommander's list, `READ_COMMANDS`): one
decimal value and CR, written as one chunk. Every other command answers
nothing, ever: a refused one pushes a code onto the error stack (LIFO, 24
deep; `SS` bit 6 while it is not empty; `SE` pops one code, 0 when empty).
No echo, no prompt, no banner. Counts on the wire are `mark4_count_scale` x
the body's config counts. Ports A-H: A-F drive the body; G and H are
accessory ports with nothing attached (positions stay 0, no limit switch).

It powers up in pendant mode (`SC` bit 7 = 0): motion and set commands push
16 and do nothing until the host takes control with `TH` (`TX` gives it
back). A teach pendant is present (`SS` bit 3 clear), so MarkCommander's
`while ss == "128"` wait works. Where the sources are silent: a read with a
bad parameter answers nothing (a code could be taken for a value); `HH`
homes E, D, B, C, F (the gripper closes first and opens at the end); `IX`
and `IB` 9-16 read the limit switches, 1 = closed; xyz commands (`MX`, `PX`
...) and program transfer are not simulated (accepted and ignored, except
`FR`, which is unknown); `DS`, `XS`, `SR`, `ST` are accepted and ignored.

>>> from rhino.config import load_default_config
>>> from rhino.sim.clock import VirtualClock
>>> from rhino.sim.robot import SimulatedRhino
>>> server = Mark4Server(SimulatedRhino(load_default_config(), VirtualClock()))
>>> def send(text): return b"".join(server.receive(c) for c in text)
>>> send(b"pd,f,400\\r"), send(b"SE\\r"), send(b"SE\\r")   # pendant mode: refused with 16
(b'', b'16\\r', b'0\\r')
>>> send(b"TH\\r"), send(b"PD,F,400\\r"), send(b"PW,F\\r"), send(b"MC\\r"), send(b"SS\\r")
(b'', b'', b'400\\r', b'', b'128\\r')
"""

from __future__ import annotations

import re
from collections.abc import Callable

from rhino.config import MOTOR_LETTERS
from rhino.controller.mark4_protocol import (
    BAD_MODE,
    BUSY,
    ERROR_STACK_DEPTH,
    HARD_HOME_FAILED,
    INVALID_COMMAND,
    INVALID_MOTOR,
    LINE_ERROR,
    MARK4_MOTORS,
    MISSING_PARAMETER,
    NO_HARD_HOME,
    NO_MOVE_DATA,
    OUT_OF_BOUNDS,
    PENDANT_ACTIVE,
    READ_COMMANDS,
    STALL_BASE,
    SWITCH_NOT_FOUND_BASE,
    TOO_LONG,
    WIRE_LIMIT_COUNTS,
)
from rhino.sim.mark4_reads import Mark4Reads
from rhino.sim.robot import SimulatedRhino

CR = 0x0D
LF = 0x0A
# The firmware's input buffer (rhinochip-os: 64 bytes); a longer line is error 14.
MAX_LINE = 64
ARM_MOTORS = ("B", "C", "D", "E", "F")  # what MC, MI, HA and HG move in XR-3 mode
HOME_ORDER = ("E", "D", "B", "C", "F")  # the sources are silent; the UIUC Mark III order
_LINE = re.compile(r"([A-Z]{2})((?:,[^,]*)*)")
_INT = re.compile(r"[+-]?\d{1,6}")


class Refused(Exception):
    """A command the firmware does not carry out; `code` goes onto the error stack."""

    def __init__(self, code: int) -> None:
        self.code = code


# name: (parameters needed, refused in pendant mode)
_ARITY = {
    # reads
    "SA": 0, "SC": 0, "SE": 0, "SM": 1, "SP": 0, "SS": 0, "SU": 0, "SV": 0, "SZ": 0, "AR": 0,
    "DR": 1, "GS": 0, "HR": 1, "PA": 1, "PW": 1, "PZ": 1, "RL": 0, "UA": 0, "UH": 1, "UO": 1,
    "UT": 0, "UY": 0, "VA": 1, "VR": 1, "VX": 0, "XR": 1, "FT": 0, "RA": 1, "RB": 1, "RC": 1,
    "IB": 1, "IP": 0, "IX": 0, "OR": 0,
    # silent
    "TH": 0, "TX": 0, "HH": 0, "HA": 0, "HG": 0, "HL": 1, "HS": 0, "PD": 2, "PR": 2, "PX": 2,
    "PY": 2, "MC": 0, "MI": 0, "MS": 1, "MM": 1, "MA": 0, "MX": 0, "GC": 0, "GO": 0, "AC": 1,
    "AS": 1, "VG": 1, "VS": 2, "DS": 2, "XS": 2, "CG": 1, "CC": 1, "CM": 2, "CR": 1, "SD": 1,
    "SR": 0, "ST": 0, "KA": 2, "KB": 2, "KC": 2, "KR": 0, "KS": 0, "KX": 0, "OB": 2, "OP": 1,
    "OT": 2, "WI": 2, "WA": 0, "XA": 1, "XH": 2, "XO": 2, "XT": 1, "XY": 1,
    "TA": 0, "TC": 0, "TD": 1, "TE": 1, "TR": 0, "TS": 2, "TT": 0, "TL": 0, "TK": 0,
}  # fmt: skip
# Allowed while the pendant has control: reads, gains, TH itself (and TK/TL, which answer).
_PENDANT_OK = READ_COMMANDS | {"TH", "TX", "KA", "KB", "KC", "KR", "KS", "KX", "TK", "TL"}
# Documented as answering, though MarkCommander does not wait for them.
_EXTRA_ANSWERS = {"TT": 0, "TL": 0}


class Mark4Server(Mark4Reads):
    """Collects command lines one byte at a time; `receive` returns the reply bytes (b"" for none)."""

    protocol = "mark4"

    def __init__(self, rhino: SimulatedRhino) -> None:
        self.rhino = rhino
        self.scale = rhino.config.controller.mark4_count_scale
        self._line = bytearray()
        self._spoiled = False
        self._too_long = False
        self.errors: list[int] = []
        self.host_mode = False
        self.pendant_present = True
        self.gripper_enabled = True
        self.robot_type = 0  # 0 XR-3, 1 SCARA, 2 generic
        self.xyz_mode = False
        self.hard_homed = False
        self.gripper_closed = False
        self.system_speed_pct = 100
        self.accel_pct = 35  # rhinochip-os's default; the real one: sources silent
        self.motor_speed_pct = dict.fromkeys(MARK4_MOTORS, 100)
        self.motor_mode = dict.fromkeys(MARK4_MOTORS, 1)  # 1: trapezoidal
        self.gains = {k: dict.fromkeys(MARK4_MOTORS, 0) for k in "ABC"}
        self.dest = dict.fromkeys(MARK4_MOTORS, 0)  # destination registers, wire counts
        self.soft_home = dict.fromkeys(MARK4_MOTORS, 0)
        self.outputs = 0
        self.inputs = 0
        self.waiting_for: tuple[int, int] | None = None  # WI: (input 1-16, state)
        self.delay_until_ns = 0
        self._stalls_seen: set[str] = set()

    # ------------------------------------------------------------ the line
    def receive(self, byte: int, parity_ok: bool = True) -> bytes:
        if not parity_ok:
            self._spoiled = True
            return b""
        if byte == LF:  # a stray LF is ignored (rhinochip-os would drop the next command)
            return b""
        if byte != CR:
            if len(self._line) < MAX_LINE:
                self._line.append(byte)
            else:
                self._too_long = True
            return b""
        line, spoiled, too_long = bytes(self._line), self._spoiled, self._too_long
        self._line.clear()
        self._spoiled = self._too_long = False
        with self.rhino.lock:
            self._collect()
            if spoiled:
                self.push(LINE_ERROR)
                return b""
            if too_long:
                self.push(TOO_LONG)
                return b""
            return self.handle(line.decode("ascii", errors="replace").upper())

    def push(self, code: int) -> None:
        self.errors.append(code)
        del self.errors[:-ERROR_STACK_DEPTH]  # full: the oldest code is lost

    def handle(self, line: str) -> bytes:
        if not line:
            return b""  # an empty line: nothing at all
        match = _LINE.fullmatch(line)
        if not match or match.group(1) not in _ARITY:
            self.push(INVALID_COMMAND)
            return b""
        name = match.group(1)
        args = match.group(2).split(",")[1:]
        try:
            if len(args) < _ARITY[name] or any(a == "" for a in args[: _ARITY[name]]):
                raise Refused(MISSING_PARAMETER)
            if not self.host_mode and name not in _PENDANT_OK:
                raise Refused(PENDANT_ACTIVE)
            value = self._handler(name)(args)
        except Refused as refused:
            self.push(refused.code)
            return b""
        if name in READ_COMMANDS or name in _EXTRA_ANSWERS:
            text = value if isinstance(value, bytes) else str(value).encode()
            return text + (b"" if name == "FT" else b"\r")
        return b""

    def _handler(self, name: str) -> Callable[[list[str]], object]:
        return getattr(self, f"_{name.lower()}", self._ignored)

    # ------------------------------------------------------------ helpers
    def _motor(self, text: str, allowed: str = MARK4_MOTORS) -> str:
        if len(text) != 1 or text not in allowed:
            raise Refused(INVALID_MOTOR)
        return text

    @staticmethod
    def _int(text: str, low: int, high: int) -> int:
        if not _INT.fullmatch(text) or not low <= int(text) <= high:
            raise Refused(OUT_OF_BOUNDS)
        return int(text)

    def _actual(self, m: str) -> int:
        if m not in MOTOR_LETTERS:
            return 0  # an accessory port with nothing attached
        return int(round(self.rhino.position(m) * self.scale))

    def _moving(self) -> list[str]:
        return [m for m in MOTOR_LETTERS if self.rhino.is_moving(m)]

    def _collect(self) -> None:
        """Push the codes of what happened since the last command: stalls, a failed hard home."""
        r = self.rhino
        if r.homing_failed is not None:
            i = MARK4_MOTORS.index(r.homing_failed)
            base = SWITCH_NOT_FOUND_BASE if r.homing_failure == "switch not found" else STALL_BASE
            self.push(base + i)
            self.push(HARD_HOME_FAILED)
            self._stalls_seen.add(r.homing_failed)
            r.homing_failed = None
            self.hard_homed = False
        g = self.rhino.config.gripper
        for m, motor in r.motors.items():
            closing = m == g.motor and motor.target == g.closed_counts  # no stall detection when closing
            if motor.stalled and m not in self._stalls_seen and not closing:
                self.push(STALL_BASE + MARK4_MOTORS.index(m))
                self._stalls_seen.add(m)
            elif not motor.stalled:
                self._stalls_seen.discard(m)

    def _affected(self, letters: tuple[str, ...]) -> list[str]:
        """Motors in trapezoidal mode whose destination is not where they are."""
        return [m for m in letters if self.motor_mode[m] == 1 and self.dest[m] != self._actual(m)]

    def _start(self, letters: list[str], coordinated: bool) -> None:
        r = self.rhino
        if not letters:
            return
        if any(r.is_moving(m) for m in letters if m in MOTOR_LETTERS):
            raise Refused(BUSY)
        if self.system_speed_pct == 0 or self.accel_pct == 0 or any(self.motor_speed_pct[m] == 0 for m in letters):
            raise Refused(NO_MOVE_DATA)
        fractions = {m: self.system_speed_pct / 100 * abs(self.motor_speed_pct[m]) / 100 for m in letters}
        body = [m for m in letters if m in MOTOR_LETTERS]
        if coordinated and body:
            # All end together: each runs at the speed that takes the longest one's time.
            times = {m: abs(self.dest[m] / self.scale - r.position(m)) / (r.motors[m].speed_counts_per_s * fractions[m])
                     for m in body}
            longest = max(times.values())
            if longest > 0:
                fractions = {m: fractions[m] * times[m] / longest for m in body}
        for m in body:
            r.set_speed_fraction(m, max(fractions[m], 1e-6))
            r.set_target(m, self.dest[m] / self.scale)
            self._stalls_seen.discard(m)
        r.start(tuple(body))

    def _arm_letters(self) -> tuple[str, ...]:
        if self.robot_type == 2:
            return tuple(MOTOR_LETTERS)
        return ARM_MOTORS[:-1] if self.robot_type == 1 else ARM_MOTORS

    def _require_hard_home(self) -> None:
        if not self.hard_homed:
            raise Refused(NO_HARD_HOME)

    def _require_idle(self) -> None:
        if self._moving():
            raise Refused(BUSY)

    # ------------------------------------------------------------ modes
    def _th(self, args: list[str]) -> None:
        self.host_mode = True

    def _tx(self, args: list[str]) -> None:
        if not self.pendant_present:
            raise Refused(34)  # no teach pendant to give control to
        self.host_mode = False

    def _cg(self, args: list[str]) -> None:
        self.gripper_enabled = self._int(args[0], 0, 1) == 1

    def _cr(self, args: list[str]) -> None:
        self.robot_type = self._int(args[0], 0, 2)

    def _cc(self, args: list[str]) -> None:
        self.xyz_mode = self._int(args[0], 0, 1) == 1

    def _cm(self, args: list[str]) -> None:
        m = self._motor(args[0])
        self.motor_mode[m] = self._int(args[1], 0, 3)

    def _vg(self, args: list[str]) -> None:
        self.system_speed_pct = self._int(args[0], 0, 100)

    def _vs(self, args: list[str]) -> None:
        m = self._motor(args[0])
        self.motor_speed_pct[m] = abs(self._int(args[1], -100, 100))  # the sign means nothing here

    def _as(self, args: list[str]) -> None:
        self.accel_pct = self._int(args[0], 0, 100)

    def _set_gain(self, which: str, args: list[str]) -> None:
        self.gains[which][self._motor(args[0])] = self._int(args[1], 0, 255)

    def _ka(self, args: list[str]) -> None:
        self._set_gain("A", args)

    def _kb(self, args: list[str]) -> None:
        self._set_gain("B", args)

    def _kc(self, args: list[str]) -> None:
        self._set_gain("C", args)

    def _sd(self, args: list[str]) -> None:
        self.delay_until_ns = self.rhino.time_ns + self._int(args[0], 0, 3000) * 100_000_000

    def _ds(self, args: list[str]) -> None:
        self._motor(args[0])
        self._int(args[1], -100, 100)

    def _xs(self, args: list[str]) -> None:
        self._int(args[0], 1, 2)
        self._int(args[1], -100, 100)

    def _ignored(self, args: list[str]) -> None:
        """Accepted, not simulated (xyz, teach pendant display, diagnostics)."""

    # ------------------------------------------------------------ I/O
    def _ob(self, args: list[str]) -> None:
        bit, on = self._int(args[0], 1, 8) - 1, self._int(args[1], 0, 1)
        self.outputs = (self.outputs & ~(1 << bit)) | (on << bit)

    _ot = _ob

    def _op(self, args: list[str]) -> None:
        self.outputs = self._int(args[0], 0, 255)

    def _wi(self, args: list[str]) -> None:
        self.waiting_for = (self._int(args[0], 1, 16), self._int(args[1], 0, 1))

    # ------------------------------------------------------------ motion
    def _pd(self, args: list[str]) -> None:
        m = self._motor(args[0])
        self.dest[m] = self._int(args[1], -WIRE_LIMIT_COUNTS, WIRE_LIMIT_COUNTS)

    def _pr(self, args: list[str]) -> None:
        m = self._motor(args[0])
        moved = self.dest[m] + self._int(args[1], -WIRE_LIMIT_COUNTS, WIRE_LIMIT_COUNTS)
        if abs(moved) > WIRE_LIMIT_COUNTS:
            raise Refused(OUT_OF_BOUNDS)
        self.dest[m] = moved

    def _mc(self, args: list[str]) -> None:
        self._start(self._affected(self._arm_letters()), coordinated=True)

    def _mi(self, args: list[str]) -> None:
        self._start(self._affected(self._arm_letters()), coordinated=False)

    def _ms(self, args: list[str]) -> None:
        self._start(self._affected((self._motor(args[0]),)), coordinated=False)

    def _ma(self, args: list[str]) -> None:
        self.rhino.stop()
        self.waiting_for = None
        for m in MOTOR_LETTERS:
            self.dest[m] = self._actual(m)  # a later start does not resume the stopped move

    def _mm(self, args: list[str]) -> None:
        m = self._motor(args[0])
        if m in MOTOR_LETTERS:
            self.rhino.stop((m,))
            self.dest[m] = self._actual(m)

    def _ac(self, args: list[str]) -> None:
        m = self._motor(args[0])
        if m in MOTOR_LETTERS:
            if self.rhino.is_moving(m):
                raise Refused(BUSY)
            self.rhino.set_encoder(m, 0.0)
        self.dest[m] = 0

    def _grip(self, close: bool) -> None:
        if not self.gripper_enabled or self.robot_type == 2:
            raise Refused(BAD_MODE)
        g = self.rhino.config.gripper
        self.gripper_closed = close
        self.dest[g.motor] = int(round((g.closed_counts if close else g.open_counts) * self.scale))
        self.rhino.set_speed_fraction(g.motor, 1.0)  # full power, whatever the speeds
        self.rhino.set_target(g.motor, g.closed_counts if close else g.open_counts)
        self._stalls_seen.discard(g.motor)
        self.rhino.start((g.motor,))

    def _gc(self, args: list[str]) -> None:
        self._grip(True)

    def _go(self, args: list[str]) -> None:
        self._grip(False)

    def _hh(self, args: list[str]) -> None:
        self._require_idle()
        letters = self._arm_letters()
        if self.robot_type == 2:  # generic: zero where they are, no motion
            for m in letters:
                self.rhino.set_encoder(m, 0.0)
        else:
            gripper = self.gripper_enabled
            for m in (*letters, self.rhino.config.gripper.motor):
                self.rhino.set_speed_fraction(m, self.system_speed_pct / 100)
            self.rhino.begin_hard_home(tuple(m for m in HOME_ORDER if m in letters), gripper=gripper)
            self.gripper_closed = False
        self._homed(letters)

    def _homed(self, letters: tuple[str, ...]) -> None:
        """Destinations and the soft home become 0 (a failure, seen later, clears `hard_homed`)."""
        for m in letters:
            self.dest[m] = 0
            self.soft_home[m] = 0
        self.hard_homed = True

    def _hl(self, args: list[str]) -> None:
        m = self._motor(args[0])
        g = self.rhino.config.gripper
        if m == g.motor and self.gripper_enabled and self.robot_type != 2:
            raise Refused(BAD_MODE)  # port A is the gripper
        self._require_idle()
        if m not in MOTOR_LETTERS:  # an accessory port: no switch to find
            self.push(SWITCH_NOT_FOUND_BASE + MARK4_MOTORS.index(m))
            raise Refused(HARD_HOME_FAILED)
        self.rhino.begin_hard_home((m,))
        self.dest[m] = self.soft_home[m] = 0

    def _hs(self, args: list[str]) -> None:
        for m in MARK4_MOTORS:
            self.soft_home[m] = self._actual(m)

    def _ha(self, args: list[str]) -> None:
        self._require_hard_home()
        for m in self._arm_letters():
            self.dest[m] = 0
        self._start(self._affected(self._arm_letters()), coordinated=False)

    def _hg(self, args: list[str]) -> None:
        self._require_hard_home()
        for m in self._arm_letters():
            self.dest[m] = self.soft_home[m]
        self._start(self._affected(self._arm_letters()), coordinated=False)

    def _mx(self, args: list[str]) -> None:
        self._require_hard_home()  # xyz moves themselves are not simulated

"""Mark IV bytes: command encoders, reply parsers and the error table (no I/O).

Two letters, optional `,param` parts, then CR (`PD,F,-480\\r`). Only the read
commands answer (MarkCommander's list, `READ_COMMANDS`), each with one
decimal value and CR; every other command (`TH`, `PD`, `MC`, `HH`, `GC` ...)
answers nothing, and a refused one pushes a code onto the error stack: `SS`
bit 6 says the stack is not empty, `SE` pops one code (0 when empty).

>>> command("PD", "F", -480)
b'PD,F,-480\\r'
>>> parse_decimal(b"-480\\r", b"PA,F\\r")
-480
>>> bitmask_letters(0b10100001)
('A', 'F', 'H')
>>> error_text(105)
'motor F stalled (code 105)'
>>> describe_errors([50, 64])
'hard home failed: the limit switch of motor E was not found (codes 50, 64)'
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from rhino.controller.errors import ProtocolError, Timeout

# The ports a Mark IV drives; the app's motors are A-F, G and H are accessory ports.
MARK4_MOTORS = "ABCDEFGH"
# PD, PR, PA, PW and HR are encoder counts in this range (-32767, not -32768).
WIRE_LIMIT_COUNTS = 32767
# The error stack holds this many codes (last in, first out).
ERROR_STACK_DEPTH = 24

# The commands that answer (MarkCommander's `mustWaitResponseFromCmd`); nothing else does.
READ_COMMANDS = frozenset(
    "SE SA SC SM SP SS SU SV SZ AR DR GS HR PA PW PZ RL UA UH UO UT UY VA VR VX XR FT RA RB RC IB IP IX OR".split()
)

# SS, the system status byte.
SS_BUSY = 0x80  # a motor is executing a trapezoidal move (or homing)
SS_ERROR = 0x40  # the error stack is not empty
SS_DELAY = 0x20  # the delay timer (SD) runs
SS_WAIT = 0x10  # a wait on an input (WI) is pending
SS_NO_PENDANT = 0x08  # no teach pendant connected
# SC, the system configuration byte.
SC_HOST = 0x80  # 1: host mode (after TH), 0: pendant mode (power up, after TX)
SC_PENDANT_ENABLED = 0x40
SC_GENERIC = 0x20
SC_SCARA = 0x10
SC_GRIPPER_DISABLED = 0x08
SC_XYZ = 0x04

# The Mark IV error codes (MarkCommander's files/mark-iv-error-codes.txt).
INVALID_COMMAND = 10
OUT_OF_BOUNDS = 11
MISSING_PARAMETER = 12
TOO_LONG = 14
PENDANT_ACTIVE = 16
LINE_ERROR = 22
HARD_HOME_FAILED = 50
NO_HARD_HOME = 51
BUSY = 56
NO_MOVE_DATA = 58
BAD_MODE = 59
INVALID_MOTOR = 92
SWITCH_NOT_FOUND_BASE = 60  # + motor index, A = 60 ... H = 67
SWITCH_STUCK_BASE = 80
STALL_BASE = 100
CURRENT_LIMIT_BASE = 110

ERRORS = {
    10: "invalid command",
    11: "parameter out of bounds",
    12: "missing parameter",
    13: "expected delimiter not seen",
    14: "command string too long",
    16: "the teach pendant is active or busy",
    20: "host input buffer overflow",
    21: "host USART timed out",
    22: "host USART error (framing, parity, etc.)",
    23: "teach pendant input buffer overflow",
    24: "teach pendant USART timed out",
    25: "teach pendant USART error (framing, parity, etc.)",
    26: "teach pendant USART overrun",
    27: "host USART overrun",
    30: "bad RAM location",
    32: "the teach pendant returned a diagnostic error",
    34: "teach pendant not present",
    40: "missing label",
    41: "no program in memory",
    42: "insufficient teach pendant memory",
    43: "insufficient EEPROM memory",
    44: "can't replace the first record",
    45: "a pendant program already exists",
    50: "hard home routine failed",
    51: "hard home not set",
    52: "soft home not set",
    53: "arithmetic overflow",
    54: "trig function return error",
    55: "error stack overflow",
    56: "still executing a trapezoidal move",
    57: "inactive motor referenced",
    58: "insufficient move data (velocity or acceleration = 0)",
    59: "improper motor mode for command",
    69: "interpolation move out of bounds",
    70: "xyz position out of bounds",
    91: "invalid robot type specifier",
    92: "invalid motor specifier",
    93: "invalid controller type",
    94: "invalid pendant mode",
    95: "emergency stop",
    96: "invalid xyz specifier",
    97: "invalid xyz parameter",
    118: "aux port 1's current limit circuit was activated",
    119: "aux port 2's current limit circuit was activated",
}
# Per-motor codes: base + index of the motor (A-H).
_PER_MOTOR = {
    SWITCH_NOT_FOUND_BASE: "the limit switch of motor {} was not found",
    SWITCH_STUCK_BASE: "the limit switch of motor {} is stuck",
    STALL_BASE: "motor {} stalled",
    CURRENT_LIMIT_BASE: "motor {}'s current limit circuit was activated",
}
# Codes a garbled or lost command line leaves: the driver's read-back recovers from those.
LINE_CODES = frozenset({10, 11, 12, 13, 14, 20, 21, 22, 27, 92})

_DECIMAL = re.compile(rb"[+-]?\d{1,7}\r")


def command(name: str, *args: object) -> bytes:
    if len(name) != 2 or not name.isalpha() or not name.isupper():
        raise ValueError(f'a Mark IV command is two capital letters, got "{name}"')
    return ",".join([name, *(str(a) for a in args)]).encode("ascii") + b"\r"


def parse_decimal(raw: bytes, sent: bytes = b"") -> int:
    """The value of one CR-ended decimal answer."""
    what = f" to {sent!r}" if sent else ""
    if not raw:
        raise Timeout(f"no answer{what}", raw)
    if not raw.endswith(b"\r"):
        raise Timeout(f"the answer{what} did not end with CR", raw)
    if not _DECIMAL.fullmatch(raw):
        raise ProtocolError(f"the answer{what} is not a decimal number and CR", raw)
    return int(raw[:-1])


def parse_bitmask(raw: bytes, sent: bytes = b"") -> int:
    """An 8-bit status byte (SS, SC, SA, RL: bit 0 = A ... bit 7 = H)."""
    value = parse_decimal(raw, sent)
    if not 0 <= value < 256:
        raise ProtocolError(f"the answer to {sent!r} is not an 8-bit status byte", raw)
    return value


def bitmask_letters(mask: int) -> tuple[str, ...]:
    return tuple(m for i, m in enumerate(MARK4_MOTORS) if mask >> i & 1)


def per_motor(code: int) -> tuple[int, str] | None:
    """(base, motor letter) of a per-motor code such as 104 (motor E stalled), else None."""
    for base in _PER_MOTOR:
        if base <= code < base + len(MARK4_MOTORS):
            return base, MARK4_MOTORS[code - base]
    return None


def _meaning(code: int) -> str:
    found = per_motor(code)
    if found is not None:
        return _PER_MOTOR[found[0]].format(found[1])
    return ERRORS.get(code, "unknown error code")


def error_text(code: int) -> str:
    """What one code of the error stack means, with the code."""
    return f"{_meaning(code)} (code {code})"


def describe_errors(codes: Iterable[int]) -> str:
    """Codes drained from the stack, as one message; a hard-home failure leads with its cause."""
    codes = list(codes)
    if HARD_HOME_FAILED in codes:
        causes = [c for c in codes if c != HARD_HOME_FAILED]
        what = "; ".join(_meaning(c) for c in causes) or _meaning(HARD_HOME_FAILED)
        shown = ", ".join(str(c) for c in sorted(set(codes)))
        return f"hard home failed: {what} (codes {shown})"
    return "; ".join(error_text(c) for c in codes)


def stalled_motors(codes: Iterable[int]) -> tuple[str, ...]:
    """The motors that the codes say stalled."""
    out = []
    for c in codes:
        found = per_motor(c)
        if found is not None and found[0] == STALL_BASE and found[1] not in out:
            out.append(found[1])
    return tuple(out)

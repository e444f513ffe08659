"""Mark IV bytes: command encoders and the pure reply parser (no I/O).

Two-letter commands with comma parameters, CR after each: `PD,m,n` absolute
target, `PR,m,n` relative, `MI` start all, `MS,m` start one, `MA` stop all,
`MM,m` stop one, `PA,m` read position, `HH` hard home, `HG` go soft home,
`GC` / `GO` grip, `SA` moving bitmask, `SE` error, `RL` limit switches.
Every answer is decimal text ending in CR; actions answer 0 when taken.

>>> command("PD", "F", -480)
b'PD,F,-480\\r'
>>> parse_decimal(b"-480\\r", b"PA,F\\r")
-480
>>> bitmask_letters(0b100001)
('A', 'F')
"""

from __future__ import annotations

import re

from rhino.config import MOTOR_LETTERS
from rhino.controller.errors import ProtocolError, Timeout

_DECIMAL = re.compile(rb"[+-]?\d{1,7}\r")
ERRORS = {
    0: "no error",
    1: "unknown command",
    2: "bad argument",
    3: "a spoiled command line (parity error)",
    4: "busy with hard home",
}
STALL_BASE = 10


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
    value = parse_decimal(raw, sent)
    if not 0 <= value < 64:
        raise ProtocolError(f"the answer to {sent!r} is not a 6-motor bitmask", raw)
    return value


def bitmask_letters(mask: int) -> tuple[str, ...]:
    return tuple(m for i, m in enumerate(MOTOR_LETTERS) if mask >> i & 1)


def error_text(code: int) -> str:
    if STALL_BASE <= code < STALL_BASE + 6:
        return f"motor {MOTOR_LETTERS[code - STALL_BASE]} stalled"
    return ERRORS.get(code, f"controller error {code}")

"""Mark III bytes: command encoders and pure reply parsers (no I/O).

9600 baud, 7 data bits, even parity, 2 stop bits; CR after each command.
`Q` resets; `F+95` / `F-12` move a motor relative, at most 95 counts a
command; `F?` answers one byte whose value - 32 is the steps still to go;
`I` and `J` answer one byte each, 64 + bits for switches A, B, C and D, E, F
(bit 0 first; bit = 1 means open).

>>> move_command("F", -40)
b'F-40\\r'
>>> parse_steps(b"H", "F")
40
>>> parse_switches(b"A", "I")
{'A': True, 'B': False, 'C': False}
"""

from __future__ import annotations

from rhino.config import MOTOR_LETTERS
from rhino.controller.errors import ProtocolError, Timeout

MAX_CHUNK_COUNTS = 95
RESET = b"Q\r"
SWITCH_GROUPS = {"I": MOTOR_LETTERS[:3], "J": MOTOR_LETTERS[3:]}


def move_command(motor: str, counts: int) -> bytes:
    """`F+95` + CR; refuses what the Mark III cannot take in one command."""
    if motor not in MOTOR_LETTERS:
        raise ValueError(f'unknown motor "{motor}": expected one of A-F')
    if not -MAX_CHUNK_COUNTS <= counts <= MAX_CHUNK_COUNTS:
        raise ValueError(f"a Mark III move is at most {MAX_CHUNK_COUNTS} counts, got {counts}")
    return f"{motor}{'-' if counts < 0 else '+'}{abs(counts)}\r".encode("ascii")


def steps_query(motor: str) -> bytes:
    return f"{motor}?\r".encode("ascii")


def switch_query(group: str) -> bytes:
    return f"{group}\r".encode("ascii")


def parse_steps(raw: bytes, motor: str) -> int:
    """Steps still to go from the one-byte answer to `m?` (value - 32, 0..95)."""
    if len(raw) == 0:
        raise Timeout(f"no answer to {motor}?", raw)
    if len(raw) != 1:
        raise ProtocolError(f"the answer to {motor}? should be one byte", raw)
    steps = raw[0] - 32
    if not 0 <= steps <= MAX_CHUNK_COUNTS:
        raise ProtocolError(f"the answer to {motor}? is not a step count 0-{MAX_CHUNK_COUNTS}", raw)
    return steps


def parse_switches(raw: bytes, group: str) -> dict[str, bool]:
    """Open (True) or closed (False) for the three switches of `I` or `J`."""
    if len(raw) == 0:
        raise Timeout(f"no answer to {group}", raw)
    if len(raw) != 1 or not 64 <= raw[0] <= 71:
        raise ProtocolError(f"the answer to {group} should be one byte 64 + three switch bits", raw)
    bits = raw[0] - 64
    return {m: bool(bits >> i & 1) for i, m in enumerate(SWITCH_GROUPS[group])}


def split_chunks(total_counts: int, max_chunk: int = MAX_CHUNK_COUNTS) -> list[int]:
    """Signed chunks of at most `max_chunk`, as even as possible (no tiny tail).

    >>> split_chunks(200)
    [67, 67, 66]
    >>> split_chunks(-5)
    [-5]
    """
    if total_counts == 0:
        return []
    n = -(-abs(total_counts) // max_chunk)
    base, extra = divmod(abs(total_counts), n)
    sign = 1 if total_counts > 0 else -1
    return [sign * (base + (1 if i < extra else 0)) for i in range(n)]

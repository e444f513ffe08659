"""Mark III bytes: command encoders and pure reply parsers (no I/O).

9600 baud, 7 data bits, even parity, 2 stop bits; CR after each command;
the controller answers only the inquiries. `Q` resets; `F+95` / `F-12` add
to a motor's steps to go, at most 95 in all; `F?` answers one byte whose
value - 32 is the steps still to go. `I` answers the limit switches of
C..H as bits 0..5 and `J` those of A and B as bits 4 and 5, each as one
byte whose value - 32 is the bit field; a bit = 1 means open (the UIUC
host code, rhino_switch). Motors G and H take the same commands.

>>> move_command("F", -40)
b'F-40\\r'
>>> parse_steps(b"H", "F")
40
>>> parse_switches(b"_", "I")["C"], parse_switches(b"P", "J")
(True, {'A': True, 'B': True})
>>> parse_switches(b" ", "J")
{'A': False, 'B': False}
"""

from __future__ import annotations

from rhino.controller.errors import ProtocolError, Timeout

MAX_CHUNK_COUNTS = 95
RESET = b"Q\r"
# The motors a Mark III drives: A-F on the XR-4, G and H for accessories.
MARK3_MOTORS = "ABCDEFGH"
# Which bit of which switch read is each motor's switch (UIUC rhino_switch).
SWITCH_BITS = {
    "I": {"C": 0, "D": 1, "E": 2, "F": 3, "G": 4, "H": 5},
    "J": {"A": 4, "B": 5},
}
SWITCH_GROUPS = {group: tuple(bits) for group, bits in SWITCH_BITS.items()}
# An answer to I, J or m? is 32 + six bits: a byte 32-95 (space to underscore).
REPLY_OFFSET = 32


def move_command(motor: str, counts: int) -> bytes:
    """`F+95` + CR; refuses what the Mark III cannot take in one command."""
    if motor not in MARK3_MOTORS:
        raise ValueError(f'unknown motor "{motor}": expected one of A-H')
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
    steps = raw[0] - REPLY_OFFSET
    if not 0 <= steps <= MAX_CHUNK_COUNTS:
        raise ProtocolError(f"the answer to {motor}? is not a step count 0-{MAX_CHUNK_COUNTS}", raw)
    return steps


def parse_switches(raw: bytes, group: str) -> dict[str, bool]:
    """Open (True) or closed (False) for the motors whose switches `I` or `J` reads."""
    if len(raw) == 0:
        raise Timeout(f"no answer to {group}", raw)
    if len(raw) != 1 or not REPLY_OFFSET <= raw[0] < REPLY_OFFSET + 64:
        raise ProtocolError(f"the answer to {group} should be one byte, 32 + six switch bits (32-95)", raw)
    bits = raw[0] - REPLY_OFFSET
    return {m: bool(bits >> bit & 1) for m, bit in SWITCH_BITS[group].items()}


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

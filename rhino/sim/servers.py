"""The controller firmware of the simulated Rhino: Mark III and Mark IV, byte for byte.

A server takes the characters the host sends, one at a time, and returns the
reply bytes of each completed command line (CR ends a line; LF is ignored).
A character that arrived with a parity error (the link's 7E2 model) spoils
its whole line: the Mark III ignores the line, the Mark IV pushes error 22.

Mark III (no acknowledgements, the host keeps the counts; motors A-H, any case):
  `Q` reset; `F+95` / `F-7` add up to 95 counts to a motor's steps to go;
  `F?` answers one byte, 32 + steps still to go;
  `I` answers 32 + the switch bits of C..H (bits 0..5) and `J` 32 + those of
  A and B (bits 4 and 5); a bit = 1 means open, and bits of no switch read 1.
Mark IV: `rhino.sim.mark4_server` (only the read commands answer).

>>> from rhino.config import load_default_config
>>> from rhino.sim.clock import VirtualClock
>>> from rhino.sim.robot import SimulatedRhino
>>> server = Mark3Server(SimulatedRhino(load_default_config(), VirtualClock()))
>>> [server.receive(c) for c in b"F+40\\r"][-1], [server.receive(c) for c in b"F?\\r"][-1]
(b'', b'H')
"""

from __future__ import annotations

import abc
import re

from rhino.config import MOTOR_LETTERS
from rhino.controller.mark3_protocol import MARK3_MOTORS, REPLY_OFFSET, SWITCH_BITS
from rhino.sim.mark4_server import Mark4Server
from rhino.sim.robot import SimulatedRhino

CR = 0x0D
LF = 0x0A
MARK3_MAX_CHUNK = 95

_MARK3_MOVE = re.compile(rb"([A-H])([+-])(\d{1,2})")


class _LineServer(abc.ABC):
    """Collects a command line; `handle` answers it."""

    def __init__(self, rhino: SimulatedRhino) -> None:
        self.rhino = rhino
        self._line = bytearray()
        self._spoiled = False

    def receive(self, byte: int, parity_ok: bool = True) -> bytes:
        if not parity_ok:
            self._spoiled = True
            return b""
        if byte == LF:
            return b""
        if byte != CR:
            self._line.append(byte)
            if len(self._line) > 64:  # a runaway line without CR: drop it
                self._line.clear()
                self._spoiled = True
            return b""
        line, spoiled = bytes(self._line), self._spoiled
        self._line.clear()
        self._spoiled = False
        with self.rhino.lock:
            return self.handle(line, spoiled)

    @abc.abstractmethod
    def handle(self, line: bytes, spoiled: bool) -> bytes:
        """The answer to one complete command line (b"" for none)."""


class Mark3Server(_LineServer):
    """The Mark III: answers `m?`, `I` and `J` with one byte each, and nothing else.

    Case does not matter (the sources are silent; accepting both is the safe
    side). A command acts when its CR arrives, as the UIUC hosts send it; an
    empty line (a bare CR) is ignored.
    """

    protocol = "mark3"

    def handle(self, line: bytes, spoiled: bool) -> bytes:
        r = self.rhino
        line = line.upper()
        if spoiled or not line:
            return b""
        if line == b"Q":
            r.reset()
            return b""
        if len(line) == 2 and line[1:] == b"?" and chr(line[0]) in MARK3_MOTORS:
            return bytes([REPLY_OFFSET + min(MARK3_MAX_CHUNK, r.steps_to_go(chr(line[0])))])
        if line in (b"I", b"J"):
            bits = SWITCH_BITS[line.decode()]
            # Bits of motors without a switch (G, H) and the rest of J read 1: open.
            field = sum(1 << bit for bit in range(6) if bit not in bits.values())
            field |= sum(1 << bit for m, bit in bits.items() if m not in MOTOR_LETTERS or not r.switch_closed(m))
            return bytes([REPLY_OFFSET + field])
        match = _MARK3_MOVE.fullmatch(line)
        if match:
            counts = int(match.group(3))
            if counts <= MARK3_MAX_CHUNK:
                sign = 1 if match.group(2) == b"+" else -1
                r.add_relative(match.group(1).decode(), sign * counts)
        return b""


def make_server(protocol: str, rhino: SimulatedRhino) -> Mark3Server | Mark4Server:
    if protocol == "mark3":
        return Mark3Server(rhino)
    if protocol == "mark4":
        return Mark4Server(rhino)  # rhino.sim.mark4_server
    raise ValueError(f'unknown controller protocol "{protocol}": expected "mark3" or "mark4"')

"""The controller firmware of the simulated Rhino: Mark III and Mark IV, byte for byte.

A server takes the characters the host sends, one at a time, and returns the
reply bytes of each completed command line (CR ends a line; LF is ignored).
A character that arrived with a parity error (the link's 7E2 model) spoils
its whole line: the Mark III ignores the line, the Mark IV answers error 3.

Mark III (no acknowledgements, the host keeps the counts; motors A-H, any case):
  `Q` reset; `F+95` / `F-7` add up to 95 counts to a motor's steps to go;
  `F?` answers one byte, 32 + steps still to go, as soon as its `?` arrives;
  `I` answers 32 + the switch bits of C..H (bits 0..5) and `J` 32 + those of
  A and B (bits 4 and 5); a bit = 1 means open, and bits of no switch read 1.
Mark IV (answers are one decimal line ending in CR; counts are
  `mark4_count_scale` x config counts): `PD,m,n` `PR,m,n` `MI` `MS,m` `MA`
  `MM,m` `HH` `HG` `GC` `GO` answer 0 (done) or an error code (1 unknown
  command, 2 bad argument, 4 busy homing); `PA,m` answers the position, `SA`
  the moving bitmask (A = bit 0), `SE` the last error (3: a spoiled line,
  10 + motor index: that motor stalled), `RL` the limit switches (bit = 1
  means open). A spoiled line, or a query with a bad argument, gets no
  answer at all: an error code could be mistaken for a value.

>>> from rhino.config import load_default_config
>>> from rhino.sim.clock import VirtualClock
>>> from rhino.sim.robot import SimulatedRhino
>>> server = Mark3Server(SimulatedRhino(load_default_config(), VirtualClock()))
>>> [server.receive(c) for c in b"F+40\\r"][-1], [server.receive(c) for c in b"F?"][-1]
(b'', b'H')
"""

from __future__ import annotations

import abc
import re

from rhino.config import MOTOR_LETTERS
from rhino.controller.mark3_protocol import MARK3_MOTORS, REPLY_OFFSET, SWITCH_BITS
from rhino.sim.robot import ERROR_STALL_BASE, SimulatedRhino

CR = 0x0D
LF = 0x0A
MARK3_MAX_CHUNK = 95

ERROR_UNKNOWN_COMMAND = 1
ERROR_BAD_ARGUMENT = 2
ERROR_LINE = 3
ERROR_BUSY_HOMING = 4

_MARK3_MOVE = re.compile(rb"([A-H])([+-])(\d{1,2})")
_MARK4 = re.compile(rb"([A-Z]{2})((?:,[^,]*)*)")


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
    side). `m?` is answered as soon as its `?` arrives, so the XR-1 driver's
    `m?` without CR works too; the CR that follows is an empty line, which is
    ignored (the UIUC hosts' `m?` + CR relies on exactly that).
    """

    protocol = "mark3"

    def receive(self, byte: int, parity_ok: bool = True) -> bytes:
        if parity_ok and byte == ord("?") and len(self._line) == 1 and not self._spoiled:
            letter = chr(self._line[0]).upper()
            if letter in MARK3_MOTORS:
                self._line.clear()
                with self.rhino.lock:
                    return bytes([REPLY_OFFSET + min(MARK3_MAX_CHUNK, self.rhino.steps_to_go(letter))])
        return super().receive(byte, parity_ok)

    def handle(self, line: bytes, spoiled: bool) -> bytes:
        r = self.rhino
        line = line.upper()
        if spoiled or not line:
            return b""
        if line == b"Q":
            r.reset()
            return b""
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


class Mark4Server(_LineServer):
    protocol = "mark4"

    def __init__(self, rhino: SimulatedRhino) -> None:
        super().__init__(rhino)
        self.scale = rhino.config.controller.mark4_count_scale

    def handle(self, line: bytes, spoiled: bool) -> bytes:
        if not line and not spoiled:
            return b""  # an empty line flushes the buffer; no answer
        code = self._answer(line, spoiled)
        return b"" if code is None else str(code).encode() + b"\r"

    def _answer(self, line: bytes, spoiled: bool) -> int | None:
        r = self.rhino
        if spoiled:
            r.error_code = ERROR_LINE
            return None
        match = _MARK4.fullmatch(line)
        if not match:
            r.error_code = ERROR_UNKNOWN_COMMAND
            return ERROR_UNKNOWN_COMMAND
        name = match.group(1).decode()
        args = [a.decode(errors="replace") for a in match.group(2).split(b",")[1:]]
        queries = {"PA": 1, "SA": 0, "SE": 0, "RL": 0}
        actions = {"PD": 2, "PR": 2, "MI": 0, "MS": 1, "MA": 0, "MM": 1, "HH": 0, "HG": 0, "GC": 0, "GO": 0}
        arity = queries.get(name, actions.get(name))
        if arity is None:
            r.error_code = ERROR_UNKNOWN_COMMAND
            return ERROR_UNKNOWN_COMMAND
        if len(args) != arity or (arity >= 1 and args[0] not in MOTOR_LETTERS):
            r.error_code = ERROR_BAD_ARGUMENT
            return None if name in queries else ERROR_BAD_ARGUMENT
        if arity == 2 and not re.fullmatch(r"[+-]?\d{1,6}", args[1]):
            r.error_code = ERROR_BAD_ARGUMENT
            return ERROR_BAD_ARGUMENT
        if name in queries:
            return self._query(name, args)
        if r.homing and name not in ("MA", "MM"):
            return ERROR_BUSY_HOMING
        if name in ("MI", "MS", "HH", "HG", "GC", "GO"):
            r.error_code = 0  # the last error is that of the last motion
        self._act(name, args)
        return 0

    def _query(self, name: str, args: list[str]) -> int:
        r = self.rhino
        if name == "PA":
            return int(round(r.position(args[0]) * self.scale))
        if name == "SA":
            return sum(1 << i for i, m in enumerate(MOTOR_LETTERS) if r.is_moving(m))
        if name == "RL":
            return sum(1 << i for i, m in enumerate(MOTOR_LETTERS) if not r.switch_closed(m))
        if r.homing_failed is not None:
            return ERROR_STALL_BASE + MOTOR_LETTERS.index(r.homing_failed)
        return r.error_code

    def _act(self, name: str, args: list[str]) -> None:
        r = self.rhino
        g = r.config.gripper
        if name == "PD":
            r.set_target(args[0], int(args[1]) / self.scale)
        elif name == "PR":
            r.set_target(args[0], r.motors[args[0]].target + int(args[1]) / self.scale)
        elif name == "MI":
            r.start()
        elif name == "MS":
            r.start((args[0],))
        elif name == "MA":
            r.stop()
        elif name == "MM":
            r.stop((args[0],))
        elif name == "HH":
            r.begin_hard_home()
        elif name == "HG":
            r.soft_home()
        elif name in ("GC", "GO"):
            r.set_target(g.motor, g.closed_counts if name == "GC" else g.open_counts)
            r.start((g.motor,))


def make_server(protocol: str, rhino: SimulatedRhino) -> Mark3Server | Mark4Server:
    if protocol == "mark3":
        return Mark3Server(rhino)
    if protocol == "mark4":
        return Mark4Server(rhino)
    raise ValueError(f'unknown controller protocol "{protocol}": expected "mark3" or "mark4"')

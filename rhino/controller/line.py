"""A serial port seen as command/reply exchanges, with line-time accounting.

`SerialLine` sends one command, reads a fixed-size or CR-ended reply, maps
port failures to `DeviceLost`, and counts the characters that crossed the
line: `line_time_s` (characters x character time) is the least time that
has passed, so a stall judged on it is never judged too early.

Writes are whole under the line's lock (`SerialLine.lock`, held for one
write, never for a reply or a move): a halt from another thread
(`interject`, the e-stop) goes out at once, between two commands of a
running move, never inside one. A halt answers nothing, so it may even come
between a query and its reply.

>>> import serial
>>> port = serial.serial_for_url("loop://", timeout=0.05)
>>> line = SerialLine(port)
>>> line.exchange_fixed(b"Z\\r", 2)   # loop:// echoes: the reply is the command
b'Z\\r'
>>> round(line.line_time_s * 1000, 2)   # 4 characters at 9600 baud 8N1
4.17
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import serial

from rhino.controller.errors import DeviceLost, ProtocolError, Timeout

CR = b"\r"
# A resync gives up on a line that is not quiet after this many bytes or reply timeouts:
# late answers are a few bytes; more is noise (a wrong baud rate, a wrong device).
DRAIN_MAX_BYTES = 1024
DRAIN_TIMEOUTS = 3


def _char_s(port) -> float:
    try:
        bits = 1 + int(port.bytesize) + (0 if port.parity == serial.PARITY_NONE else 1) + float(port.stopbits)
        return bits / float(port.baudrate)
    except (AttributeError, TypeError, ValueError, ZeroDivisionError):
        return 11 / 9600


def describe_line(port) -> str:
    """The port's settings as a person reads them, e.g. "9600 baud 7E2 with RTS/CTS".

    >>> import serial
    >>> describe_line(serial.serial_for_url("loop://", bytesize=7, parity="O", stopbits=2, rtscts=True))
    '9600 baud 7O2 with RTS/CTS'
    """
    try:
        stop = float(port.stopbits)
        shown = f"{int(port.baudrate)} baud {int(port.bytesize)}{port.parity}{stop:g}"
    except (AttributeError, TypeError, ValueError):
        return "its configured line settings"
    return shown + (" with RTS/CTS" if getattr(port, "rtscts", False) is True else "")


class SerialLine:
    def __init__(self, port, reply_timeout_s: float = 0.5) -> None:
        self.port = port
        self.reply_timeout_s = reply_timeout_s
        self.char_s = _char_s(port)
        self.chars = 0
        self.exchanges = 0
        self.waited_s = 0.0
        self.last_command = b""
        # Told of every command and its reply (b"" for none), e.g. to record them.
        self.on_exchange: Callable[[bytes, bytes], None] | None = None
        self.lock = threading.RLock()  # one write at a time (never held while waiting for a reply)

    def _told(self, command: bytes, reply: bytes) -> None:
        if self.on_exchange is not None:
            self.on_exchange(command, reply)

    @property
    def line_time_s(self) -> float:
        """Characters x character time: the least time the traffic took."""
        return self.chars * self.char_s

    @property
    def elapsed_s(self) -> float:
        """Line time plus the read timeouts that ran out: time that surely passed."""
        return self.line_time_s + self.waited_s

    def _lost(self, exc: Exception) -> DeviceLost:
        name = getattr(self.port, "port", None) or "the port"
        return DeviceLost(f"lost the controller on {name}: {exc}")

    def write(self, data: bytes) -> None:
        with self.lock:
            try:
                self.port.write(data)
            except (serial.SerialException, OSError, ValueError) as exc:
                raise self._lost(exc) from None
            self.chars += len(data)

    def read(self, size: int) -> bytes:
        try:
            data = self.port.read(size)
        except (serial.SerialException, OSError, TypeError, ValueError) as exc:
            raise self._lost(exc) from None
        with self.lock:
            self.chars += len(data)
        if len(data) < size:
            self.waited_s += float(self.port.timeout or 0.0)
        return data

    def _no_strays(self, command: bytes) -> None:
        """Bytes waiting before a query are no answer to it: show them, do not misread them."""
        try:
            waiting = self.port.in_waiting
        except (serial.SerialException, OSError, ValueError, AttributeError):
            return
        if waiting:
            raw = self.read(min(int(waiting), DRAIN_MAX_BYTES))
            raise ProtocolError(f"unexpected bytes from the controller before {command!r}", raw)

    def exchange_fixed(self, command: bytes, reply_size: int) -> bytes:
        """Send a command; read exactly `reply_size` bytes or raise Timeout."""
        self.exchanges += 1
        self.last_command = command
        self._no_strays(command)
        self.write(command)
        raw = self.read(reply_size)
        self._told(command, raw)
        if len(raw) < reply_size:
            raise Timeout(f"no complete answer to {command!r} within {self.reply_timeout_s:g} s", raw)
        return raw

    def exchange_line(self, command: bytes, max_size: int = 16) -> bytes:
        """Send a command; read up to and including CR, or raise Timeout.

        Bounded by bytes (`max_size`) and by time (twice the reply timeout), so a
        peer that trickles or floods cannot hold the line.
        """
        self.exchanges += 1
        self.last_command = command
        self._no_strays(command)
        self.write(command)
        raw = bytearray()
        deadline = time.monotonic() + max(self.reply_timeout_s, 0.0) * 2
        while len(raw) < max_size:
            chunk = self.read(1)
            if not chunk:
                break
            raw += chunk
            if chunk == CR:
                self._told(command, bytes(raw))
                return bytes(raw)
            if time.monotonic() > deadline:
                break
        self._told(command, bytes(raw))
        if len(raw) >= max_size:
            raise ProtocolError(f"the answer to {command!r} runs past {max_size} bytes without a CR", bytes(raw))
        raise Timeout(f"no CR-ended answer to {command!r} within {self.reply_timeout_s:g} s", bytes(raw))

    def send(self, command: bytes) -> None:
        """A command that gets no answer (Mark III moves)."""
        self.exchanges += 1
        self.last_command = command
        self.write(command)
        self._told(command, b"")

    def interject(self, command: bytes) -> None:
        """A command that gets no answer (a halt), from another thread: written whole now,
        whatever exchange runs; it is not that exchange's `last_command`.

        >>> import serial
        >>> line = SerialLine(serial.serial_for_url("loop://", timeout=0.05))
        >>> line.send(b"F+20\\r"); line.interject(b"Q\\r"); line.last_command, line.read(9)
        (b'F+20\\r', b'F+20\\rQ\\r')
        """
        self.write(command)
        self._told(command, b"")

    def discard_input(self) -> None:
        """Drop the input waiting now, at most `DRAIN_MAX_BYTES` of it.

        Not pyserial's `reset_input_buffer`: on a socket:// port it reads for as
        long as bytes keep coming, so a flooding peer would hold it for ever.
        """
        dropped = 0
        while dropped < DRAIN_MAX_BYTES:
            try:
                waiting = int(self.port.in_waiting)
            except (serial.SerialException, OSError, ValueError) as exc:
                raise self._lost(exc) from None
            if waiting <= 0:
                return
            chunk = self.read(min(waiting, DRAIN_MAX_BYTES - dropped))
            if not chunk:
                return
            dropped += len(chunk)

    def resync(self) -> None:
        """After a bad exchange: end any half line at the device, drop stray input.

        The lone CR only ever completes a line the device already holds. Input
        is drained until the line has been quiet for a reply timeout, so a late
        answer cannot be taken for the next one. A line that does not go quiet
        within `DRAIN_TIMEOUTS` reply timeouts or `DRAIN_MAX_BYTES` is noise:
        ProtocolError, showing what came.
        """
        self.write(CR)
        budget_s = max(self.reply_timeout_s, 0.05) * DRAIN_TIMEOUTS
        deadline = time.monotonic() + budget_s
        noise = bytearray()
        while chunk := self.read(64):  # the port's timeout is the reply timeout
            noise += chunk
            flooded = len(noise) >= DRAIN_MAX_BYTES
            if flooded or time.monotonic() > deadline:
                what = f" to {self.last_command!r}" if self.last_command else ""
                how = "without a pause" if flooded else f"and kept coming for {budget_s:g} s"
                raise ProtocolError(
                    f"no reply{what} within {self.reply_timeout_s:g} s: {len(noise)} bytes of noise arrived "
                    f"{how} (is it a Rhino controller, at {describe_line(self.port)}?)",
                    bytes(noise),
                )
        self.discard_input()

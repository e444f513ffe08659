"""The emulated serial line between a host and the simulated controller.

Each character takes (1 start + data + parity + stop bits) / baud seconds:
at 9600 baud 7E2 that is 11 / 9600 s, about 1.15 ms. Characters queue on
each direction of the line; the controller acts on a command when its CR
arrives and its reply goes back character by character. On the virtual
clock, waiting for a reply jumps the clock, so the timing is exact and free.

Worked example: `F?` + CR and its one-byte answer are 4 characters, 4.58 ms.

>>> from rhino.config import load_default_config
>>> from rhino.sim.clock import VirtualClock
>>> from rhino.sim.faults import FaultInjector
>>> from rhino.sim.robot import SimulatedRhino
>>> clock = VirtualClock()
>>> link = SimLink(SimulatedRhino(load_default_config(), clock), "mark3", clock, FaultInjector())
>>> link.write(b"F?\\r"); link.read(1, timeout_s=0.1), round(clock.now_ns() / 1e6, 2)
(b' ', 4.58)
"""

from __future__ import annotations

import heapq
import itertools
import math

from rhino.sim.clock import NS_PER_S, RealClock, VirtualClock
from rhino.sim.faults import FaultInjector
from rhino.sim.robot import SimulatedRhino
from rhino.sim.servers import make_server


class LineDisconnected(Exception):
    """The simulated cable was unplugged (fault injection) or the link closed."""


def char_time_s(baudrate: int = 9600, bytesize: int = 7, parity: str = "E", stopbits: float = 2) -> float:
    """Seconds per character on an asynchronous line (start bit included).

    >>> round(char_time_s() * 1000, 4)
    1.1458
    """
    bits = 1 + bytesize + (0 if parity == "N" else 1) + stopbits
    return bits / baudrate


class SimLink:
    """Both directions of one serial line to a simulated controller."""

    def __init__(
        self,
        rhino: SimulatedRhino,
        protocol: str,
        clock: RealClock | VirtualClock,
        faults: FaultInjector,
        char_s: float | None = None,
    ) -> None:
        self.rhino = rhino
        self.server = make_server(protocol, rhino)
        self.protocol = protocol
        self.clock = clock
        self.faults = faults
        self.char_ns = int(round((char_s if char_s is not None else char_time_s()) * NS_PER_S))
        self._seq = itertools.count()
        self._incoming: list[tuple[int, int, int, bool]] = []  # (arrival, seq, byte, parity_ok)
        self._outgoing: list[tuple[int, int, int]] = []  # (available, seq, byte)
        self._tx_free_ns = 0
        self._rx_free_ns = 0
        self.closed = False
        self.chars_sent = 0
        self.chars_received = 0
        rhino.before_access = self._sync_to_now

    # ------------------------------------------------------------ host side
    def _check(self) -> None:
        if self.closed:
            raise LineDisconnected("the simulated line is closed")
        if self.faults.disconnected:
            raise LineDisconnected("the simulated Rhino was disconnected")

    def write(self, data: bytes) -> None:
        """The host sends bytes; they arrive one character time apart."""
        self._check()
        with self.rhino.lock:
            now = self.clock.now_ns()
            for byte in data:
                arrival = max(now, self._tx_free_ns) + self.char_ns
                self._tx_free_ns = arrival
                self.chars_sent += 1
                kind = self.faults.decide("to_device", byte, arrival)
                if kind == "drop":
                    continue
                if kind == "delay":  # the line holds: this byte and all after it come late
                    arrival += int(self.faults.delay_s * NS_PER_S)
                    self._tx_free_ns = arrival
                heapq.heappush(self._incoming, (arrival, next(self._seq), byte & 0x7F, kind != "corrupt"))

    def read(self, size: int, timeout_s: float | None) -> bytes:
        """Up to `size` bytes, waiting at most `timeout_s` (None: an hour) for them."""
        self._check()
        timeout_s = 3600.0 if timeout_s is None else timeout_s
        deadline = self.clock.now_ns() + int(timeout_s * NS_PER_S)
        out = bytearray()
        while True:
            now = self.clock.now_ns()
            with self.rhino.lock:
                self._process_until(now)
                while self._outgoing and self._outgoing[0][0] <= now and len(out) < size:
                    out.append(heapq.heappop(self._outgoing)[2])
                if len(out) >= size or now >= deadline:
                    return bytes(out)
                next_ns = self._next_wake_ns()
            self.clock.wait_until_ns(int(min(next_ns, deadline)))
            self._check()

    def in_waiting(self) -> int:
        with self.rhino.lock:
            now = self.clock.now_ns()
            self._process_until(now)
            return sum(1 for t, _, _ in self._outgoing if t <= now)

    def discard_input(self) -> None:
        """What the host has received but not read is thrown away."""
        with self.rhino.lock:
            now = self.clock.now_ns()
            self._process_until(now)
            self._outgoing = [e for e in self._outgoing if e[0] > now]
            heapq.heapify(self._outgoing)

    def _next_wake_ns(self) -> float:
        """The next moment something can reach the host: a reply byte, or a CR at the device.

        Only a CR makes the controller act, so the characters before it need no wake-up
        of their own (one sleep per command instead of one per character).
        """
        upcoming = [self._outgoing[0][0]] if self._outgoing else []
        crs = [t for t, _, byte, _ in self._incoming if byte == 0x0D]
        if crs:
            upcoming.append(min(crs))
        elif self._incoming:
            upcoming.append(max(t for t, _, _, _ in self._incoming))
        return min(upcoming) if upcoming else math.inf

    def next_event_ns(self) -> int | None:
        """When the next character arrives at either end (None: the line is quiet)."""
        with self.rhino.lock:
            upcoming = [q[0][0] for q in (self._outgoing, self._incoming) if q]
            return min(upcoming) if upcoming else None

    def close(self) -> None:
        self.closed = True
        if self.rhino.before_access == self._sync_to_now:
            self.rhino.before_access = None

    # ------------------------------------------------------------ device side
    def _sync_to_now(self) -> None:
        self._process_until(self.clock.now_ns())

    def _process_until(self, t_ns: int) -> None:
        r = self.rhino
        while self._incoming and self._incoming[0][0] <= t_ns:
            arrival, _, byte, parity_ok = heapq.heappop(self._incoming)
            r.advance_to_ns(arrival)
            r.processing = True
            try:
                reply = self.server.receive(byte, parity_ok)
            finally:
                r.processing = False
            # A reply reaches the host as one chunk when its last byte has crossed the line
            # (a host that reads whatever is there, as MarkCommander does, gets it whole).
            chunk = []
            for out in reply:
                available = max(arrival, self._rx_free_ns) + self.char_ns
                self._rx_free_ns = available
                self.chars_received += 1
                kind = self.faults.decide("to_host", out, available)
                if kind == "drop":
                    continue
                if kind == "corrupt":
                    out = 0  # the host's tty reports a parity error as NUL
                if kind == "delay":
                    available += int(self.faults.delay_s * NS_PER_S)
                    self._rx_free_ns = available
                chunk.append(out)
            for out in chunk:
                heapq.heappush(self._outgoing, (self._rx_free_ns, next(self._seq), out))

"""Fault injection on the simulated serial line: drop, corrupt or delay bytes; unplug.

A delayed byte holds up the line: it and everything after it come late.
A corrupted byte has one of its 7 data bits flipped. On a 7E2 line the
receiver's parity check catches a single flipped bit: the simulated
controller sees a parity error, and the host reads a NUL in its place (what a
POSIX tty with input parity checking, as pyserial sets it for 7E2, delivers).
Every injected fault is logged, so a test can compare them with what the
driver reported.

>>> faults = FaultInjector()
>>> faults.configure(corrupt_fraction=1.0, seed=1)
>>> faults.decide("to_host", ord("A"), 0)
'corrupt'
>>> len(faults.injected)
1
"""

from __future__ import annotations

import random
import threading
from dataclasses import dataclass

DIRECTIONS = ("to_device", "to_host")


@dataclass(frozen=True)
class InjectedFault:
    time_ns: int
    direction: str
    kind: str
    byte: int


class FaultInjector:
    """Decides, byte by byte, whether the line loses, spoils or delays it. Thread-safe."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.drop_fraction = 0.0
        self.corrupt_fraction = 0.0
        self.delay_fraction = 0.0
        self.delay_s = 0.05
        self.directions: tuple[str, ...] = DIRECTIONS
        self._random = random.Random(0)
        self.injected: list[InjectedFault] = []
        self.disconnected = False

    def configure(
        self,
        *,
        drop_fraction: float = 0.0,
        corrupt_fraction: float = 0.0,
        delay_fraction: float = 0.0,
        delay_s: float = 0.05,
        direction: str = "both",
        seed: int | None = None,
    ) -> None:
        """Set the fractions (0..1) of bytes to drop, corrupt and delay by `delay_s`."""
        for name, value in (("drop_fraction", drop_fraction), ("corrupt_fraction", corrupt_fraction),
                            ("delay_fraction", delay_fraction)):
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must be between 0 and 1, got {value}")
        if drop_fraction + corrupt_fraction + delay_fraction > 1.0:
            raise ValueError("the drop, corrupt and delay fractions add up to more than 1")
        if delay_s < 0:
            raise ValueError(f"delay_s must not be negative, got {delay_s}")
        if direction not in ("both", *DIRECTIONS):
            raise ValueError(f'direction must be "both", "to_device" or "to_host", got "{direction}"')
        with self._lock:
            self.drop_fraction = drop_fraction
            self.corrupt_fraction = corrupt_fraction
            self.delay_fraction = delay_fraction
            self.delay_s = delay_s
            self.directions = DIRECTIONS if direction == "both" else (direction,)
            if seed is not None:
                self._random = random.Random(seed)

    def clear(self) -> None:
        """No more faults (the log is kept)."""
        self.configure()

    def decide(self, direction: str, byte: int, time_ns: int) -> str | None:
        """None (deliver), "drop", "corrupt" or "delay" for one byte."""
        with self._lock:
            if direction not in self.directions:
                return None
            total = self.drop_fraction + self.corrupt_fraction + self.delay_fraction
            if total <= 0.0:
                return None
            u = self._random.random()
            if u < self.drop_fraction:
                kind = "drop"
            elif u < self.drop_fraction + self.corrupt_fraction:
                kind = "corrupt"
            elif u < total:
                kind = "delay"
            else:
                return None
            self.injected.append(InjectedFault(time_ns, direction, kind, byte))
            return kind

    def disconnect(self) -> None:
        """Unplug the line: the host's next read or write fails."""
        self.disconnected = True

    def reconnect(self) -> None:
        self.disconnected = False

"""Clocks for the simulator: real time, or a virtual clock that tests step.

Both count integer nanoseconds from their own start.

>>> clock = VirtualClock()
>>> clock.advance_s(0.25)
>>> clock.now_ns()
250000000
>>> clock.is_virtual
True
"""

from __future__ import annotations

import threading
import time

NS_PER_S = 1_000_000_000


class RealClock:
    """Monotonic wall time; `wait_until_ns` sleeps."""

    is_virtual = False

    def __init__(self) -> None:
        self._start_ns = time.monotonic_ns()

    def now_ns(self) -> int:
        return time.monotonic_ns() - self._start_ns

    def wait_until_ns(self, t_ns: int) -> None:
        delay_ns = t_ns - self.now_ns()
        if delay_ns > 0:
            time.sleep(delay_ns / NS_PER_S)


class VirtualClock:
    """Time that moves only when told to: waiting is instant, so tests never sleep.

    `wait_until_ns` jumps ahead; `advance_s` steps. Never goes backwards.
    """

    is_virtual = True

    def __init__(self, start_ns: int = 0) -> None:
        self._now_ns = start_ns
        self._lock = threading.Lock()

    def now_ns(self) -> int:
        return self._now_ns

    def wait_until_ns(self, t_ns: int) -> None:
        with self._lock:
            if t_ns > self._now_ns:
                self._now_ns = t_ns

    def advance_s(self, seconds: float) -> None:
        if seconds < 0:
            raise ValueError(f"a clock cannot go back: got {seconds} s")
        self.wait_until_ns(self._now_ns + int(round(seconds * NS_PER_S)))


def make_clock(kind: str) -> RealClock | VirtualClock:
    """`real` or `fast` (the virtual clock), as the CLI's --sim-clock names them."""
    if kind == "real":
        return RealClock()
    if kind in ("fast", "virtual"):
        return VirtualClock()
    raise ValueError(f'unknown simulator clock "{kind}": expected "real" or "fast"')

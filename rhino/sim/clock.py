"""Clocks for the simulator: real time, or a virtual clock that tests step.

Both count integer nanoseconds from their own start.

>>> clock = VirtualClock()
>>> clock.advance_s(0.25)
>>> clock.now_ns()
250000000
>>> clock.is_virtual
True

A test can hold the virtual clock: the world's threads then wait (in real time)
instead of jumping ahead, until it is released. `hold_when(condition)` lets it run
until the condition holds at one of their waits, and holds it there.

>>> clock.hold(); clock.held
True
>>> clock.advance_s(0.5); clock.now_ns()  # the holder still steps it by hand
750000000
>>> clock.release(); clock.held
False
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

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

    Held (`hold()`, or `hold_when(condition)` once the condition is met), a wait
    blocks its thread until `release()`: the simulated world stands still while a
    test acts, whatever the machine's speed. The thread that holds the clock is
    never blocked by its own hold (it would wait for itself): the test's thread,
    where the UI runs too, can still step the clock, send an e-stop or read.
    """

    is_virtual = True

    def __init__(self, start_ns: int = 0) -> None:
        self._now_ns = start_ns
        self._changed = threading.Condition()
        self._held_by: int | None = None  # the holder's thread ident while held
        self._hold_when: Callable[[], bool] | None = None
        self._hold_when_by: int | None = None
        self.waiting_threads = 0  # threads blocked by the hold now

    def now_ns(self) -> int:
        return self._now_ns

    @property
    def held(self) -> bool:
        return self._held_by is not None

    def wait_until_ns(self, t_ns: int) -> None:
        me = threading.get_ident()
        with self._changed:
            while True:
                if self._hold_when is not None and me != self._hold_when_by and self._hold_when():
                    self._held_by, self._hold_when = self._hold_when_by, None
                    self._changed.notify_all()  # a test waiting for the hold wakes
                if self._held_by is None or self._held_by == me:
                    break
                self.waiting_threads += 1
                self._changed.notify_all()
                try:
                    self._changed.wait()
                finally:
                    self.waiting_threads -= 1
            if t_ns > self._now_ns:
                self._now_ns = t_ns

    def advance_s(self, seconds: float) -> None:
        if seconds < 0:
            raise ValueError(f"a clock cannot go back: got {seconds} s")
        with self._changed:
            self._now_ns += int(round(seconds * NS_PER_S))

    def hold(self) -> None:
        """From now on, every other thread's wait blocks until `release()`."""
        with self._changed:
            self._held_by, self._hold_when = threading.get_ident(), None
            self._changed.notify_all()

    def hold_when(self, condition: Callable[[], bool]) -> None:
        """Run on, and hold at the first wait (of another thread) at which `condition()` is true.

        The condition is called on the world's threads, under the clock's lock: it must be
        quick and take no other lock (read a flag or a counter).
        """
        with self._changed:
            self._hold_when, self._hold_when_by = condition, threading.get_ident()

    def release_until(self, condition: Callable[[], bool]) -> None:
        """`release()` and `hold_when(condition)` in one step: the world cannot run past the
        condition between the two."""
        with self._changed:
            self._held_by = None
            self._hold_when, self._hold_when_by = condition, threading.get_ident()
            self._changed.notify_all()

    def release(self) -> None:
        """Let time run again (a pending `hold_when` is dropped too)."""
        with self._changed:
            self._held_by, self._hold_when = None, None
            self._changed.notify_all()

    def wait_held(self, timeout_s: float) -> bool:
        """Block until the clock is held (True), or `timeout_s` passes (False)."""
        with self._changed:
            return self._changed.wait_for(lambda: self._held_by is not None, timeout_s)

    def wait_blocked(self, count: int = 1, timeout_s: float = 30.0) -> bool:
        """Block until `count` threads wait on the hold (True), or `timeout_s` passes (False)."""
        with self._changed:
            return self._changed.wait_for(lambda: self.waiting_threads >= count, timeout_s)


def make_clock(kind: str) -> RealClock | VirtualClock:
    """`real` or `fast` (the virtual clock), as the CLI's --sim-clock names them."""
    if kind == "real":
        return RealClock()
    if kind in ("fast", "virtual"):
        return VirtualClock()
    raise ValueError(f'unknown simulator clock "{kind}": expected "real" or "fast"')

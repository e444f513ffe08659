"""One Mark III motor's move as the host tracks it: counts given, taken, still to go.

A Mark III reports only each motor's steps to go (0-95). The host adds to
them (top-ups) and counts: the motor has moved `taken - steps_to_go` from
where it started, in the move's direction. A top-up is `pending` until a
reading shows it taken (or lost).

>>> mo = Motion.of(-120, start=10)
>>> top_up_counts(0, mo.unsent)   # a stopped motor: as much as fits, leaving no tiny tail
89
>>> mo.send(89, steps_to_go=0, real_s=0.0, line_s=0.0); mo.take()
>>> mo.counts_at(60), mo.unsent
(-19, 31)
>>> top_up_counts(60, mo.unsent)  # room for 35, 31 left: all of it
31
"""

from __future__ import annotations

from dataclasses import dataclass

from rhino.controller.mark3_protocol import MAX_CHUNK_COUNTS


def least_top_up(max_chunk: int = MAX_CHUNK_COUNTS) -> int:
    """The smallest top-up sent to a moving motor: big enough for a reading to show it.

    >>> least_top_up(), least_top_up(20)
    (31, 6)
    """
    return max(1, max_chunk // 3)


def top_up_counts(steps_to_go: int, unsent: int, max_chunk: int = MAX_CHUNK_COUNTS, least: int | None = None) -> int:
    """How many counts to add to a motor's steps to go now (0: wait for the next pass).

    As rhino_ammove: fill the controller up to `max_chunk` steps to go, at most
    what is left to send. A moving motor gets no top-up smaller than `least`
    (a small one could not be told taken from lost), and none that would leave
    a tail smaller than `least`; a stopped motor gets whatever is left.

    >>> top_up_counts(70, 500), top_up_counts(60, 500), top_up_counts(0, 5)
    (0, 35, 5)
    """
    least = least_top_up(max_chunk) if least is None else least
    if unsent <= 0:
        return 0
    room = max_chunk - steps_to_go
    counts = min(room, unsent)
    if 0 < unsent - counts < least:
        counts = unsent - least
    if steps_to_go > 0 and counts < least:
        return 0
    return max(0, counts)


@dataclass
class Motion:
    """A move of `total` counts in direction `sign` from `start` (host counts)."""

    sign: int
    start: int
    total: int
    taken: int = 0  # counts the controller surely took
    pending: int = 0  # the last top-up, not yet judged
    pending_from: int = 0  # steps to go read just before it was sent
    sent_real_s: float = 0.0
    sent_line_s: float = 0.0
    last: int = 0  # steps to go at the last reading
    idle_line_s: float = 0.0
    idle_polls: int = 0
    resends: int = 0
    fresh: bool = True  # no reading yet: the stall clock starts at the first
    done: bool = False

    @classmethod
    def of(cls, delta_counts: int, start: int) -> Motion:
        return cls(sign=1 if delta_counts > 0 else -1, start=start, total=abs(delta_counts))

    @property
    def unsent(self) -> int:
        return self.total - self.taken - self.pending

    def counts_at(self, steps_to_go: int) -> int:
        """Where the motor is when it has `steps_to_go` left of what it surely took."""
        return self.start + self.sign * (self.taken - steps_to_go)

    def most_steps_possible(self) -> int:
        """More steps to go than this cannot be: a reading above it is garbled."""
        return self.last + self.pending

    def send(self, counts: int, steps_to_go: int, real_s: float, line_s: float) -> None:
        self.pending, self.pending_from = counts, steps_to_go
        self.sent_real_s, self.sent_line_s = real_s, line_s

    def take(self) -> None:
        self.taken += self.pending
        self.pending = 0

    def drop_pending(self) -> None:
        self.pending = 0

    def finish(self, cancelled_steps: int) -> None:
        """The move ends here: the last `cancelled_steps` of what was taken will not run."""
        self.taken -= cancelled_steps
        self.total = self.taken
        self.pending = 0
        self.done = True

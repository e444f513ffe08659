"""The replay clock: publish a recording onto a bus with its recorded timing.

Seek to a time, play at 0.1x-10x, pause, step one message. Each message is
decoded back to its `rhino.topics.messages` type and published with its recorded
`log_time_ns`, spaced in wall time as it was recorded (divided by the
rate), so a subscriber cannot tell replay from live.

`advance(now_s)` publishes what is due at wall time `now_s`; a thread
(`start()`) calls it with `time.monotonic()`. Tests drive `advance` with
their own times, so they never sleep.

>>> import io
>>> from mcap.writer import Writer
>>> from recordings.codec import encode
>>> from rhino.topics.bus import Bus, LOG
>>> from rhino.topics.messages import LogLine
>>> buf = io.BytesIO(); w = Writer(buf); w.start()
>>> cid = w.register_channel(LOG, "json", w.register_schema("foxglove.Log", "jsonschema", b"{}"))
>>> for t in (0, 10**9): w.add_message(cid, t, encode("foxglove.Log", LogLine(f"t={t/1e9}"), t), t)
>>> w.finish()
>>> bus = Bus(); got = []; _ = bus.subscribe(LOG, got.append)
>>> clock = ReplayClock(Recording(buf), bus)
>>> clock.play(now_s=100.0); clock.advance(now_s=100.5)   # returns when the next is due
101.0
>>> [e.message.text for e in got]
['t=0.0']
>>> _ = clock.advance(now_s=101.0); [e.message.text for e in got]
['t=0.0', 't=1.0']
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterable, Iterator

from recordings.codec import DecodeError, decode, known_schema
from recordings.errors import RecordingError
from recordings.reader import RawMessage, Recording
from rhino.topics.bus import Bus, BusError, Envelope

_log = logging.getLogger(__name__)
MIN_RATE, MAX_RATE = 0.1, 10.0
_BATCH = 500  # messages taken per lock hold, so controls stay responsive during catch-up


class ReplayClock:
    """Plays `recording` onto `bus`. Thread-safe: controls may come from the UI thread.

    Positions are absolute log times in ns (`recording.summary.start_ns`..`end_ns`).
    Messages of topics the bus does not know, or that do not decode, are
    skipped and counted in `skipped`; `on_bad_message(topic, text)` (the clock's
    thread) is told of each that does not decode (a NaN in a recorded world).
    """

    def __init__(self, recording: Recording, bus: Bus, *, topics: Iterable[str] | None = None) -> None:
        self.recording = recording
        self.bus = bus
        self.topics = tuple(topics) if topics is not None else None
        self.start_ns = recording.summary.start_ns
        self.end_ns = recording.summary.end_ns
        # State under _lock; messages are published outside it (a subscriber may
        # wait on the UI thread, which may be calling pause()), in order under _publishing.
        self._lock = threading.RLock()
        self._publishing = threading.Lock()
        self._wake = threading.Condition(self._lock)
        self._generation = 0
        self._rate = 1.0
        self._playing = False
        self._position_ns = self.start_ns
        self._anchor_wall_s = 0.0
        self._anchor_log_ns = self.start_ns
        self._iter: Iterator[RawMessage] | None = None
        self._next: RawMessage | None = None
        self._thread: threading.Thread | None = None
        self._closing = False
        self.published = 0
        self.skipped = 0
        self.on_bad_message: Callable[[str, str], None] | None = None
        self.seek(self.start_ns)

    # ------------------------------------------------------------ state
    @property
    def rate(self) -> float:
        return self._rate

    @property
    def playing(self) -> bool:
        return self._playing

    @property
    def position_ns(self) -> int:
        """The log time replay has reached (the last published message, or the seek target)."""
        return self._position_ns

    @property
    def finished(self) -> bool:
        with self._lock:
            return self._peek() is None

    # --------------------------------------------------------- controls
    def seek(self, log_time_ns: int, now_s: float | None = None) -> None:
        """Continue from the first message at or after `log_time_ns` (clamped to the file).

        While playing, play goes on from there; `now_s` is the wall time of the seek.
        """
        with self._lock:
            t = min(max(int(log_time_ns), self.start_ns), max(self.end_ns, self.start_ns))
            self._iter = self.recording.iter_messages(self.topics, start_ns=t)
            self._next = None
            self._position_ns = t
            self._anchor_log_ns = t
            self._anchor_wall_s = time.monotonic() if now_s is None else now_s
            self._changed()

    def quiet(self) -> threading.Lock:
        """Held, no message is published: `with clock.quiet(): clock.seek(t); ...` makes
        sure nothing of the old position reaches a subscriber after the seek."""
        return self._publishing

    def _changed(self) -> None:
        self._generation += 1
        self._wake.notify_all()

    def seek_offset_s(self, offset_s: float) -> None:
        """Seek to `offset_s` seconds after the first message."""
        self.seek(self.start_ns + int(offset_s * 1e9))

    def set_rate(self, rate: float, now_s: float | None = None) -> None:
        """Play at `rate` times real time, 0.1 to 10."""
        if not MIN_RATE <= rate <= MAX_RATE:
            raise RecordingError(f"replay rate {rate:g}: expected {MIN_RATE:g} to {MAX_RATE:g}")
        with self._lock:
            now = time.monotonic() if now_s is None else now_s
            if self._playing:
                self._anchor_log_ns = self._due_ns(now)
                self._anchor_wall_s = now
            self._rate = float(rate)
            self._changed()

    def play(self, now_s: float | None = None) -> None:
        with self._lock:
            if not self._playing:
                self._playing = True
                self._anchor_wall_s = time.monotonic() if now_s is None else now_s
                self._anchor_log_ns = self._position_ns
            self._changed()

    def pause(self, now_s: float | None = None) -> None:
        with self._lock:
            if self._playing:
                now = time.monotonic() if now_s is None else now_s
                self._position_ns = max(self._position_ns, min(self._due_ns(now), self._next_time()))
                self._playing = False
            self._changed()

    def step(self) -> Envelope | None:
        """Pause and publish the next message; None at the end of the recording."""
        with self._publishing:
            with self._lock:
                self._playing = False
                self._changed()
            while True:
                with self._lock:
                    msg = self._take()
                    if msg is not None:
                        self._position_ns = msg.log_time_ns
                if msg is None:
                    return None
                env = self._publish(msg)
                if env is not None:
                    return env

    # ------------------------------------------------------------ timing
    def _due_ns(self, now_s: float) -> int:
        return self._anchor_log_ns + int((now_s - self._anchor_wall_s) * self._rate * 1e9)

    def _next_time(self) -> int:
        nxt = self._peek()
        return nxt.log_time_ns if nxt is not None else self.end_ns

    def advance(self, now_s: float | None = None) -> float | None:
        """Publish every message due by wall time `now_s`; return when the next one is due.

        Returns None when paused or at the end.
        """
        with self._publishing:
            while True:
                batch, wake_at, more = self._collect_due(now_s)
                for raw in batch:
                    self._publish(raw)
                if not more:
                    return wake_at

    def _collect_due(self, now_s: float | None) -> tuple[list[RawMessage], float | None, bool]:
        """Take up to _BATCH due messages: (messages, next wake time, more are due)."""
        with self._lock:
            if not self._playing:
                return [], None, False
            now = time.monotonic() if now_s is None else now_s
            due = self._due_ns(now)
            batch: list[RawMessage] = []
            while len(batch) < _BATCH:
                nxt = self._peek()
                if nxt is None:
                    self._playing = False
                    return batch, None, False
                if nxt.log_time_ns > due:
                    self._position_ns = max(self._position_ns, due)
                    wake_at = self._anchor_wall_s + (nxt.log_time_ns - self._anchor_log_ns) / (self._rate * 1e9)
                    return batch, wake_at, False
                self._take()  # nxt, the message just peeked
                batch.append(nxt)
                self._position_ns = nxt.log_time_ns
            return batch, None, True

    # ------------------------------------------------------------ thread
    def start(self) -> None:
        """Run `advance` in a background thread until `close()`."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="replay", daemon=True)
            self._thread.start()

    def close(self) -> None:
        with self._lock:
            self._closing = True
            self._changed()
        if self._thread is not None:
            self._thread.join()
            self._thread = None

    def _run(self) -> None:
        while True:
            with self._lock:
                if self._closing:
                    return
                generation = self._generation
            try:
                wake_at = self.advance()
            except RecordingError as exc:
                _log.error("replay stopped: %s", exc)
                with self._lock:
                    self._playing = False
                wake_at = None
            with self._lock:
                if self._closing:
                    return
                if self._generation == generation:  # nothing changed while publishing
                    timeout = None if wake_at is None else max(0.0, wake_at - time.monotonic())
                    self._wake.wait(timeout)

    # --------------------------------------------------------- messages
    def _peek(self) -> RawMessage | None:
        if self._next is None and self._iter is not None:
            self._next = next(self._iter, None)
            if self._next is None:
                self._iter = None
        return self._next

    def _take(self) -> RawMessage | None:
        msg = self._peek()
        self._next = None
        return msg

    def _publish(self, raw: RawMessage) -> Envelope | None:
        if raw.message_encoding != "json" or not known_schema(raw.schema_name):
            self.skipped += 1
            return None
        try:
            message = decode(raw.schema_name, raw.data)
            env = self.bus.publish(raw.topic, message, raw.log_time_ns)
        except (DecodeError, BusError, RecordingError) as exc:
            self.skipped += 1
            _log.debug("replay skipped a message on %s: %s", raw.topic, exc)
            if self.on_bad_message is not None:
                rel_s = (raw.log_time_ns - self.start_ns) / 1e9
                self.on_bad_message(raw.topic, f"{raw.topic} at {rel_s:.3f} s: skipped: {exc}")
            return None
        self.published += 1
        return env

"""Markers for the replay timeline: what happened when in a recording, from its topics.

Each marker is derived from recorded topics only (nothing the app keeps elsewhere):

- program runs: `/rhino/program` start and end (end, abort, error) of a taught program;
- Hanoi moves: `/rhino/program` runs named "hanoi": the run's start and end, and
  each move (the first step event of a new unit);
- pick-and-place steps: `/rhino/pick_place` outcomes (refused, started, done, failed, stopped);
- e-stops: `/rhino/pendant` events whose command is "e-stop" (the app records the
  key since issue 15); older recordings have only the `/log` line "E-STOP: ...";
- errors: `/log` lines of level error or fatal;
- captures: camera frames recorded as captured (PNG on `/camera/image/compressed`),
  and calibrations published after the session's start (a wizard saved one).

`MarkerBuilder` is the pure part (decoded messages in, markers out);
`recording_markers` reads a file, decoding no camera image.

>>> from rhino.topics.bus import LOG, PROGRAM
>>> from rhino.topics.messages import LogLine, ProgramRun
>>> b = MarkerBuilder(start_ns=0)
>>> b.add(PROGRAM, 10**9, ProgramRun("hanoi", "start", 0, 3, "hanoi: 3 moves"))
>>> b.add(PROGRAM, 2 * 10**9, ProgramRun("hanoi", "step", 0, 3, "move 1 of 3 (block 1 from base 1 to base 3): lift"))
>>> b.add(LOG, 3 * 10**9, LogLine("jog F failed", "error"))
>>> [(m.time_ns // 10**9, m.kind, m.label) for m in b.markers]
[(1, 'hanoi', 'Hanoi: start: hanoi: 3 moves'), (2, 'hanoi', 'Hanoi move 1 of 3 (block 1 from base 1 to base 3)'), (3, 'error', 'jog F failed')]
"""

from __future__ import annotations

import bisect
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from recordings.codec import DecodeError, decode
from recordings.reader import Recording
from rhino.topics.bus import (
    CAMERA_CALIBRATION,
    CAMERA_IMAGE,
    LOG,
    PENDANT,
    PICK_PLACE_OUTCOME,
    PROGRAM,
    TABLE_CALIBRATION,
    TABLE_HOMOGRAPHY,
)
from rhino.topics.messages import LogLine, PendantEvent, PickPlaceOutcome, ProgramRun

# The kinds, in the order the help's legend lists them, with what each marks.
KINDS: dict[str, str] = {
    "program": "a program run starts or ends",
    "hanoi": "a Tower of Hanoi run starts or ends, and each move",
    "pick_place": "a pick-and-place step (refused, started, done, failed, stopped)",
    "estop": "an e-stop",
    "error": "an error in the log",
    "capture": "a captured camera frame or a new calibration",
}
ESTOP_COMMAND = "e-stop"  # the PendantEvent.command the app records for the e-stop key
HANOI_PROGRAM = "hanoi"  # rhino.tasks.hanoi_runner.PROGRAM_NAME (not imported: recordings stays below tasks)
PICK_PLACE_PROGRAMS = ("pick", "place")  # pick-and-place runs: marked from /rhino/pick_place
CALIBRATION_TOPICS = (CAMERA_CALIBRATION, TABLE_CALIBRATION, TABLE_HOMOGRAPHY)
MARKER_TOPICS = (PROGRAM, PICK_PLACE_OUTCOME, PENDANT, LOG, CAMERA_IMAGE, *CALIBRATION_TOPICS)
# The calibration a session loads is published as it starts: not a marker.
STARTUP_NS = 3_000_000_000
# One marker for the topics of one saved calibration (published together).
SAME_EVENT_NS = 1_000_000_000
BACK_SLACK_NS = 300_000_000
_ENDS = {"end": "end", "abort": "stopped", "error": "failed"}


@dataclass(frozen=True)
class Marker:
    """One thing that happened at `time_ns` (log time): `kind` is a key of KINDS."""

    time_ns: int
    kind: str
    label: str


@dataclass(frozen=True)
class CapturedFrame:
    """A camera frame recorded as captured (the marker needs no pixels)."""


class MarkerBuilder:
    """Markers from decoded messages fed in log-time order (`add`)."""

    def __init__(self, start_ns: int) -> None:
        self.start_ns = start_ns
        self.markers: list[Marker] = []
        self._hanoi_unit: int | None = None
        self._last_calibration_ns: int | None = None

    def add(self, topic: str, time_ns: int, message: object) -> None:
        if topic == PROGRAM and isinstance(message, ProgramRun):
            self._program(time_ns, message)
        elif topic == PICK_PLACE_OUTCOME and isinstance(message, PickPlaceOutcome):
            self._mark(time_ns, "pick_place", f"{message.kind}: {message.state or 'outcome'}: {message.message}")
        elif topic == PENDANT and isinstance(message, PendantEvent) and message.command == ESTOP_COMMAND:
            self._estop(time_ns, "E-STOP")
        elif topic == LOG and isinstance(message, LogLine):
            if message.text.startswith("E-STOP"):
                self._estop(time_ns, message.text)
            elif message.level in ("error", "fatal"):
                self._mark(time_ns, "error", message.text)
        elif topic == CAMERA_IMAGE and isinstance(message, CapturedFrame):
            self._mark(time_ns, "capture", "camera frame captured")
        elif topic in CALIBRATION_TOPICS:
            self._calibration(topic, time_ns)

    def _mark(self, time_ns: int, kind: str, label: str) -> None:
        self.markers.append(Marker(time_ns, kind, label))

    def _program(self, time_ns: int, run: ProgramRun) -> None:
        if run.program in PICK_PLACE_PROGRAMS:
            return
        hanoi = run.program == HANOI_PROGRAM
        kind, title = ("hanoi", "Hanoi") if hanoi else ("program", f"program {run.program}")
        if run.event == "start":
            self._hanoi_unit = None
            self._mark(time_ns, kind, f"{title}: start: {run.detail}" if run.detail else f"{title}: start")
        elif run.event in _ENDS:
            self._hanoi_unit = None
            self._mark(time_ns, kind, f"{title}: {_ENDS[run.event]}: {run.detail}")
        elif hanoi and run.event == "step" and run.step_index != self._hanoi_unit and run.detail.startswith("move"):
            # The first step event of a unit: that move begins.
            self._hanoi_unit = run.step_index
            self._mark(time_ns, kind, f"Hanoi {run.detail.split(':')[0]}")

    def _estop(self, time_ns: int, label: str) -> None:
        # The app records both the key and its log line: one marker.
        if any(m.kind == "estop" and abs(m.time_ns - time_ns) < SAME_EVENT_NS for m in self.markers[-5:]):
            return
        self._mark(time_ns, "estop", label)

    def _calibration(self, topic: str, time_ns: int) -> None:
        last, self._last_calibration_ns = self._last_calibration_ns, time_ns
        if time_ns - self.start_ns < STARTUP_NS:
            return
        if last is not None and time_ns - last < SAME_EVENT_NS and self.markers and self.markers[-1].kind == "capture":
            return
        self._mark(time_ns, "capture", f"calibration saved ({topic})")


def _captured(data: bytes) -> bool:
    """Whether a recorded frame's JSON says PNG (captured); the image is not decoded.

    >>> _captured(b'{"timestamp":{"sec":1,"nsec":0},"frame_id":"camera","format":"png","data":"iVBO"}')
    True
    >>> _captured(b'{"format": "jpeg", "data": "/9j/"}')
    False
    """
    head = data[:512]  # the codec writes "format" before "data"
    if b'"data"' not in head:
        head = data
    head = head.replace(b" ", b"")
    return b'"format":"png"' in head


def recording_markers(recording: Recording) -> list[Marker]:
    """Every marker of `recording`, in time order (messages that do not decode are skipped)."""
    builder = MarkerBuilder(recording.summary.start_ns)
    for raw in recording.iter_messages(MARKER_TOPICS):
        if raw.topic == CAMERA_IMAGE:
            if _captured(raw.data):
                builder.add(raw.topic, raw.log_time_ns, CapturedFrame())
            continue
        try:
            message = decode(raw.schema_name, raw.data)
        except DecodeError:
            continue
        builder.add(raw.topic, raw.log_time_ns, message)
    return builder.markers


def next_marker(markers: Sequence[Marker], time_ns: int, direction: int) -> Marker | None:
    """The first marker after `time_ns` (direction +1) or the last before it (-1), or None.

    Back skips a marker passed less than BACK_SLACK_NS ago (just jumped to it, and
    playing on): pressed twice, it goes on to the one before, as media players do.

    >>> S = 10**9
    >>> ms = [Marker(t * S, "error", "") for t in (10, 20, 30)]
    >>> next_marker(ms, 20 * S, +1).time_ns // S, next_marker(ms, 20 * S + 10**8, -1).time_ns // S
    (30, 10)
    >>> next_marker(ms, 30 * S, +1) is None, next_marker(ms, 21 * S, -1).time_ns // S
    (True, 20)
    """
    times = [m.time_ns for m in markers]
    if direction > 0:
        i = bisect.bisect_right(times, time_ns)
        return markers[i] if i < len(markers) else None
    i = bisect.bisect_left(times, time_ns - BACK_SLACK_NS)
    return markers[i - 1] if i > 0 else None


def kinds_present(markers: Iterable[Marker]) -> list[str]:
    """The kinds among `markers`, in KINDS order."""
    present = {m.kind for m in markers}
    return [k for k in KINDS if k in present]

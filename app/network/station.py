"""A station of a lab room: its bus on Zenoh, its heartbeat, its one remote command (issue 17).

`StationPublisher` publishes every bus topic under `rhino/<station>/<topic>`
with the recording's codec (`recordings.codec.encode`), the camera as small
JPEG thumbnails at `thumbnail_hz` (the local recording keeps every frame),
and a `StationStatus` eight times a second (`STATUS_HZ`). It declares a liveliness token,
so classrooms see it come and go. Zenoh reconnects by itself: a station that
loses the network keeps running and recording, and publishes again when the
network returns.

Never stalling the robot: a bus callback only puts the envelope in a bounded
queue (dropped and counted when full); one thread encodes and puts, and a
topic nobody subscribes to is not even encoded.

The one command a station takes from the network is the e-stop (stopping is
the safe direction), and only with a proof of the lab's secret
(`app.network.estop_proof`) made after this station started; a refusal is logged
on the station's `/log`, at most `ESTOP_LINES_PER_S` lines a second a sender
(every refusal counts as one sender: its name is unproven), the rest counted.
No motion, program or gripper command is ever taken from the network: the only
subscriber-like thing a station declares is that queryable.

A station name is one station's: `start()` asks the router whether
`rhino/<station>`'s liveliness token is already held, and refuses to start
(NetError, with the reason) if it is.

>>> from rhino.topics.messages import ProgramRun
>>> tracker = StatusTracker("bench3", "simulator")
>>> tracker.take(PROGRAM, ProgramRun("hanoi", "step", 2, 7, ""))
>>> tracker.status().state
'Hanoi move 3 of 7'
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable
from typing import Any

import cv2

from app.network.estop_proof import ProofChecker
from app.network.lab_net import (
    STATUS_HZ,
    NetError,
    NetOptions,
    estop_key,
    lab_secret,
    open_session,
    station_key,
    status_key,
    topic_key,
)
from recordings.codec import DEFAULT_IMAGES, ImageOptions, encode
from rhino.tasks.hanoi_runner import PROGRAM_NAME as HANOI_NAME
from rhino.text import LineBudget, visible, visible_name
from rhino.topics.bus import (
    CAMERA_IMAGE,
    ENCODERS,
    JOINT_STATES,
    LOG,
    PICK_PLACE_OUTCOME,
    PICK_PLACE_REQUEST,
    PROGRAM,
    Bus,
    Envelope,
    Subscription,
)
from rhino.topics.messages import LogLine
from rhino.topics.station_status import StationStatus
from rhino.topics.vision_messages import CameraFrame

_log = logging.getLogger(__name__)
_STOP = object()
THUMBNAIL_IMAGES = ImageOptions(jpeg_quality=60)
_RUNNING_EVENTS = ("start", "step", "pause")
# What the status is made of (taken on the publishing thread, whoever listens).
TRACKED_TOPICS = frozenset({JOINT_STATES, ENCODERS, PROGRAM, PICK_PLACE_REQUEST, PICK_PLACE_OUTCOME, LOG})
LOG_NAME = "station"
ESTOP_LINES_PER_S = 2  # a flood of e-stop queries costs the station's log two lines a second a sender
REFUSED_SOURCE = "refused"  # every refused request is one source: the sender it names is unproven
LIVE_CHECK_TIMEOUT_S = 5.0  # the router answers at once; only a hang takes this long


class StatusTracker:
    """The station's status, from what its bus carries (plain; fed one message at a time)."""

    def __init__(self, station: str, robot: str, recording: str = "") -> None:
        self.station, self.robot, self.recording = station, robot, recording
        self.joint_names: tuple[str, ...] = ()
        self.angles_deg: tuple[float, ...] = ()
        self.estopped = False
        self.moving = False
        self.last_error = ""
        self.estop_by = ""
        self.run_text = ""
        self.picking = False

    def take(self, topic: str, message: Any) -> None:
        if topic == JOINT_STATES:
            self.joint_names = tuple(j.name for j in message.joints)
            self.angles_deg = tuple(message.angles_deg)
        elif topic == ENCODERS:
            self.estopped = message.estopped
            self.moving = any(m.moving for m in message.motors) or bool(message.busy)
            if message.error:
                self.last_error = message.error
            if not self.estopped:
                self.estop_by = ""
        elif topic == PROGRAM:
            if message.event in _RUNNING_EVENTS and message.step_count:
                n = min(message.step_index + 1, message.step_count)
                what = "Hanoi move" if message.program == HANOI_NAME else "program"
                self.run_text = f"{what} {n} of {message.step_count}"
            else:
                self.run_text = ""
            if message.event == "error" and message.detail:
                self.last_error = message.detail
        elif topic == PICK_PLACE_REQUEST:
            self.picking = True
        elif topic == PICK_PLACE_OUTCOME:
            self.picking = message.state == "started"
        elif topic == LOG and message.level in ("error", "fatal"):
            self.last_error = message.text

    def status(self) -> StationStatus:
        state = ("pick and place" if self.picking else self.run_text or ("moving" if self.moving else "idle"))
        return StationStatus(self.station, self.robot, state, self.estopped, self.last_error[:200],
                             self.recording, self.joint_names, self.angles_deg, self.estop_by)


def thumbnail(frame: CameraFrame, width_px: int) -> CameraFrame:
    """The frame scaled down to `width_px` wide (never up), as a JPEG-bound frame."""
    h, w = frame.image_bgr.shape[:2]
    if w <= width_px:
        return CameraFrame(frame.image_bgr, frame.frame_id)
    size = (width_px, max(1, round(h * width_px / w)))
    return CameraFrame(cv2.resize(frame.image_bgr, size, interpolation=cv2.INTER_AREA), frame.frame_id)


def refuse_a_live_name(options: NetOptions) -> None:
    """NetError if another session already holds `options.station`'s liveliness token.

    Asked on a short client session: a peer's liveliness query (Zenoh 1.10) is not
    answered with the tokens the router knows, a client's is. No router now: nobody
    can be live on it, and the station starts (it joins when the router comes).
    """
    assert options.station is not None
    try:
        probe = open_session(options, "client")
    except NetError:
        return
    try:
        replies = probe.liveliness().get(station_key(options.station), timeout=LIVE_CHECK_TIMEOUT_S)
        holders = [str(reply.ok.key_expr) for reply in replies if reply.ok is not None]
    finally:
        probe.close()
    if holders:
        raise NetError(f"station name {options.station!r} is already live on the lab's network (another "
                       "process holds it; two would share one tile and one e-stop): end that one, or "
                       "give this one another --station NAME")


class StationPublisher:
    """Publishes `bus` as station `options.station` until `stop()`; `estop(sender)` stops the arm."""

    def __init__(self, bus: Bus, options: NetOptions, *, robot: str, estop: Callable[[str], None],
                 recording: Callable[[], str] = lambda: "", log: Callable[[str, str], None] | None = None,
                 queue_limit: int = 1024,
                 clock_ns: Callable[[], int] = time.time_ns,
                 log_clock_s: Callable[[], float] = time.monotonic) -> None:
        assert options.station is not None
        self.bus, self.options, self.station = bus, options, options.station
        self.tracker = StatusTracker(self.station, robot)
        self._recording = recording
        self._log = log  # log(text, level): None puts the line on the bus's /log
        self._estop = estop
        self.clock_ns = clock_ns
        self._checker = ProofChecker(lab_secret(options), started_ns=clock_ns())
        self._budget = LineBudget(lines_per_s=ESTOP_LINES_PER_S, clock=log_clock_s)
        self._budget_lock = threading.Lock()  # the queryable's callbacks run on Zenoh's threads
        self._queue: queue.Queue = queue.Queue(maxsize=queue_limit)
        self._publishers: dict[str, Any] = {}
        self._matching: dict[str, bool] = {}
        self._session: Any = None
        self._handles: list[Any] = []
        self._thread: threading.Thread | None = None
        self._sub: Subscription | None = None
        self._next_thumbnail_ns = 0
        self.sent = 0
        self.dropped = 0
        self.refused = 0

    # ------------------------------------------------------------------ control
    def start(self) -> None:
        """Open the session (NetError if the options are wrong; an absent router is retried)."""
        import zenoh

        self._refuse_a_live_name()
        self._session = open_session(self.options, "peer")
        # Requests made before now are refused: the nonces of the last run are gone with it.
        self._checker.started_ns = self.clock_ns()
        self._handles = [
            self._session.liveliness().declare_token(station_key(self.station)),
            self._session.declare_queryable(estop_key(self.station), self._on_estop),
        ]
        self._status_publisher = self._session.declare_publisher(
            status_key(self.station), congestion_control=zenoh.CongestionControl.DROP)
        self._declare_publishers()
        self._thread = threading.Thread(target=self._run, name=f"station-{self.station}", daemon=True)
        self._thread.start()
        self._sub = self.bus.subscribe_all(self._on_envelope)

    def _refuse_a_live_name(self) -> None:
        refuse_a_live_name(self.options)

    def stop(self) -> None:
        if self._sub is not None:
            self._sub.close()
            self._sub = None
        if self._thread is not None:
            self._put(_STOP, block=True)
            self._thread.join(timeout=5)
            self._thread = None
        for handle in self._handles[::-1] + list(self._publishers.values()):
            try:
                handle.undeclare()
            except Exception:
                pass
        self._handles, self._publishers = [], {}
        if self._session is not None:
            self._session.close()
            self._session = None

    # ------------------------------------------------------------------ bus -> network
    def _put(self, item: object, block: bool = False) -> None:
        try:
            self._queue.put(item, block=block, timeout=1 if block else None)
        except queue.Full:
            self.dropped += 1

    def _on_envelope(self, envelope: Envelope) -> None:
        # On the publisher's thread: the status's part at once, and a topic nobody on the
        # network subscribes to goes no further (not queued, not encoded).
        topic = envelope.topic
        if topic in TRACKED_TOPICS:
            self.tracker.take(topic, envelope.message)
        if not self._matching.get(topic, False):
            return
        if topic == CAMERA_IMAGE:
            # The network gets thumbnails at thumbnail_hz; the recording has every frame.
            if envelope.log_time_ns < self._next_thumbnail_ns:
                return
            self._next_thumbnail_ns = envelope.log_time_ns + int(1e9 / max(0.1, self.options.thumbnail_hz))
        self._put(envelope)

    def _declare_publishers(self) -> None:
        """One publisher a bus topic, each with a listener that keeps whether anyone subscribes."""
        import zenoh

        for topic in self.bus.topics:
            publisher = self._session.declare_publisher(
                topic_key(self.station, topic.name), congestion_control=zenoh.CongestionControl.DROP)
            self._publishers[topic.name] = publisher

            def on_matching(status, name=topic.name) -> None:
                self._matching[name] = status.matching

            self._handles.append(publisher.declare_matching_listener(on_matching))
            self._matching[topic.name] = publisher.matching_status.matching

    def _run(self) -> None:
        period_s = 1.0 / STATUS_HZ
        next_status = time.monotonic()
        while True:
            try:
                item = self._queue.get(timeout=max(0.0, next_status - time.monotonic()))
            except queue.Empty:
                item = None
            if item is _STOP:
                return
            if item is not None:
                self._send(item)
            if time.monotonic() >= next_status:
                next_status += period_s
                if next_status < time.monotonic():  # a stall: no burst of heartbeats after it
                    next_status = time.monotonic() + period_s
                self._send_status()

    def _send(self, envelope: Envelope) -> None:
        try:
            message = envelope.message
            if envelope.topic == CAMERA_IMAGE:
                message = thumbnail(message, self.options.thumbnail_width_px)
            images = THUMBNAIL_IMAGES if envelope.topic == CAMERA_IMAGE else DEFAULT_IMAGES
            data = encode(self.bus.topic(envelope.topic).schema_name, message, envelope.log_time_ns, images)
            self._publishers[envelope.topic].put(data)
            self.sent += 1
        except Exception:  # the network side must never take the station down
            _log.exception("station: could not publish %s", envelope.topic)

    def _send_status(self) -> None:
        self.tracker.recording = self._recording()
        try:
            self._status_publisher.put(encode("rhino.StationStatus", self.tracker.status(), self.clock_ns()))
        except Exception:
            _log.exception("station: could not publish the status")

    # ------------------------------------------------------------------ network -> e-stop
    def _on_estop(self, query: Any) -> None:
        # On a Zenoh thread: whatever the query holds, it gets an answer and no traceback.
        try:
            payload = query.payload.to_bytes() if query.payload is not None else None
            accepted, text = self._checker.check(payload, str(query.key_expr), self.clock_ns())
        except Exception as exc:  # a checker's bug must not leave the sender without an answer
            accepted, text = False, f"refused: the request could not be read ({type(exc).__name__})"
        if accepted:
            sender = visible_name(text)  # proven by the MAC, but still outside text
            self.tracker.estop_by = sender
            self._estop(sender)
            reply = f"stopped {self.station} (e-stop from {sender}; it clears only at the station)"
            self._log_budgeted(sender, f"e-stop from the network ({sender}): the arm is stopped; clear it here")
        else:
            self.refused += 1
            reply = f"{text} ({self.station})"
            self._log_budgeted(REFUSED_SOURCE, f"an e-stop from the network was {text}")
        try:
            query.reply(estop_key(self.station), reply.encode())  # its own key: a wildcard query learns who
        except Exception:
            _log.warning("station: could not answer an e-stop (the sender's query is gone)")

    def _log_budgeted(self, source: str, text: str) -> None:
        """`text` on the log unless `source` has used its lines this second (then counted)."""
        with self._budget_lock:
            if not self._budget.admit(source):
                return
            dropped = self._budget.take_dropped(source)
        more = f" ({dropped} more from {source} dropped)" if dropped else ""
        self._log_line("warning", visible(text + more))

    def _log_line(self, level: str, text: str) -> None:
        try:
            if self._log is not None:
                self._log(text, level)
                return
            self.bus.publish(LOG, LogLine(text, level, LOG_NAME))
        except Exception:
            _log.exception("station: could not log %s", text)

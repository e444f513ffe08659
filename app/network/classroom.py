"""The classroom's side of a lab room: every station seen on Zenoh, as tiles (issue 17).

`ClassroomWatcher` subscribes to the stations' heartbeats
(`rhino/*/station/status`), their camera thumbnails and their liveliness
tokens, and keeps one `StationTile` a station. A station silent for
`LOST_AFTER_S` (2 s), or whose token went away (its process ended, its link
closed), is marked lost; a message from it again marks it back. Nothing a
station sends can crash the classroom: a payload that is too large or does not
decode is dropped and counted, with a log line.

The watcher's model works without a network: the Zenoh callbacks only call
`ingest_status`, `ingest_thumbnail` and `mark_liveliness`, which a test may
call too.

>>> from rhino.topics.station_status import StationStatus
>>> w = ClassroomWatcher(NetOptions(endpoint="tcp/127.0.0.1:7447"), clock_ns=lambda: 0)
>>> w.ingest_status(StationStatus("bench2", "simulator", "idle", False, "", "", (), ()), now_ns=0)
>>> [(t.name, t.lost) for t in w.tiles()]
[('bench2', False)]
>>> w.check_lost(now_ns=2_100_000_000)
True
>>> [(t.name, t.lost) for t in w.tiles()]
[('bench2', True)]
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from app.network.estop_proof import make_request
from app.network.lab_net import (
    MAX_PAYLOAD_BYTES,
    ROOT,
    STATUS_SUFFIX,
    NetError,
    NetOptions,
    check_station_name,
    estop_key,
    lab_secret,
    open_session,
    station_of_key,
    topic_key,
    topic_of_key,
)
from recordings.codec import IMAGE_SCHEMA, decode
from recordings.errors import RecordingError
from rhino.text import LineBudget, visible, visible_name
from rhino.topics.bus import CAMERA_IMAGE, TOPICS
from rhino.topics.station_status import StationStatus

_log = logging.getLogger(__name__)

LOST_AFTER_S = 2.0  # silent this long (ten heartbeats) is lost: checked every 0.25 s, marked within 3 s
ESTOP_TIMEOUT_S = 2.0
DROP_LINES_PER_S = 2
REPLY_MAX_CHARS = 300
_TEXT_FIELDS = ("station", "robot", "state", "last_error", "recording", "estop_by")


def valid_station(name: object) -> str | None:
    """`name` if it is a station name (`app.network.lab_net.check_station_name`), else None.

    >>> valid_station("bench1"), valid_station("[red]X"), valid_station(3)
    ('bench1', None, None)
    """
    if not isinstance(name, str):
        return None
    try:
        return check_station_name(name)
    except NetError:
        return None


def status_problem(status: StationStatus) -> str | None:
    """What is wrong with a decoded status's types (a peer may send anything), None if nothing.

    >>> status_problem(StationStatus("b1", "sim", {"x": 1}, False, "", "", (), ()))
    "field 'state' is a dict (expected text)"
    """
    for name in _TEXT_FIELDS:
        value = getattr(status, name)
        if not isinstance(value, str):
            return f"field {name!r} is a {type(value).__name__} (expected text)"
    if not isinstance(status.estopped, bool):
        return f"field 'estopped' is a {type(status.estopped).__name__} (expected true or false)"
    if len(status.joint_names) != len(status.angles_deg) or len(status.angles_deg) > 16:
        return "joint_names and angles_deg differ in length or list more than 16 joints"
    return None


@dataclass(frozen=True)
class StationTile:
    """What the classroom knows of one station."""

    name: str
    status: StationStatus | None  # None until its first heartbeat
    thumbnail_bgr: np.ndarray | None  # the newest camera thumbnail
    last_seen_ns: int  # the watcher's clock (monotonic) at its newest message
    lost: bool
    updates: int  # heartbeats received (a tile's update rate is their rate)


@dataclass(frozen=True)
class EstopReply:
    """A station's answer to a remote e-stop (or the lack of one)."""

    station: str
    accepted: bool
    text: str


class ClassroomWatcher:
    """The stations of a lab room, as tiles; `start()` joins the network."""

    def __init__(self, options: NetOptions, clock_ns: Callable[[], int] = time.monotonic_ns,
                 sender: str = "classroom") -> None:
        self.options = options
        self.clock_ns = clock_ns
        self.sender = sender
        self.version = 0
        self.dropped = 0  # payloads that were too large or did not decode
        self._tiles: dict[str, StationTile] = {}
        self._lock = threading.Lock()
        self._listeners: list[Callable[[], None]] = []
        self._session: Any = None
        self._handles: list[Any] = []
        self._secret: bytes | None = None
        self._drop_budget = LineBudget(lines_per_s=DROP_LINES_PER_S)

    # ------------------------------------------------------------------ the model
    def tiles(self) -> tuple[StationTile, ...]:
        with self._lock:
            return tuple(self._tiles[name] for name in sorted(self._tiles))

    def tile(self, name: str) -> StationTile | None:
        with self._lock:
            return self._tiles.get(name)

    def add_listener(self, callback: Callable[[], None]) -> None:
        """`callback()` after every change (on the thread that made it: a UI posts a message)."""
        self._listeners.append(callback)

    def remove_listener(self, callback: Callable[[], None]) -> None:
        if callback in self._listeners:
            self._listeners.remove(callback)

    def _changed(self) -> None:
        for callback in list(self._listeners):
            try:
                callback()
            except Exception:  # a listener's bug must not stop the watcher
                _log.exception("classroom listener failed")

    def _update(self, name: str, now_ns: int, **changes: Any) -> None:
        with self._lock:
            old = self._tiles.get(name) or StationTile(name, None, None, now_ns, False, 0)
            self._tiles[name] = replace(old, last_seen_ns=now_ns, lost=False, **changes)
            self.version += 1
        self._changed()

    def ingest_status(self, status: StationStatus, now_ns: int | None = None) -> None:
        now_ns = self.clock_ns() if now_ns is None else now_ns
        old = self.tile(status.station)
        self._update(status.station, now_ns, status=status, updates=(old.updates if old else 0) + 1)

    def ingest_thumbnail(self, station: str, image_bgr: np.ndarray, now_ns: int | None = None) -> None:
        self._update(station, self.clock_ns() if now_ns is None else now_ns, thumbnail_bgr=image_bgr)

    def mark_liveliness(self, station: str, alive: bool, now_ns: int | None = None) -> None:
        """A station's token appeared (alive) or went away (its process ended or its link broke)."""
        now_ns = self.clock_ns() if now_ns is None else now_ns
        if alive:
            self._update(station, now_ns)
            return
        with self._lock:
            old = self._tiles.get(station)
            if old is None or old.lost:
                return
            self._tiles[station] = replace(old, lost=True)
            self.version += 1
        self._changed()

    def check_lost(self, now_ns: int | None = None) -> bool:
        """Mark lost every station silent for LOST_AFTER_S; whether any tile changed."""
        now_ns = self.clock_ns() if now_ns is None else now_ns
        with self._lock:
            silent = [n for n, t in self._tiles.items()
                      if not t.lost and now_ns - t.last_seen_ns > LOST_AFTER_S * 1e9]
            for name in silent:
                self._tiles[name] = replace(self._tiles[name], lost=True)
            if silent:
                self.version += 1
        if silent:
            self._changed()
        return bool(silent)

    def drop(self, key: str, why: str) -> None:
        with self._lock:
            self.dropped += 1
            source = visible_name(station_of_key(key) or key)
            if not self._drop_budget.admit(source):
                return
            more = self._drop_budget.take_dropped(source)
        _log.warning("dropped a payload on %s: %s%s", visible_name(key), visible(why),
                     f" ({more} more from {source} dropped)" if more else "")

    # ------------------------------------------------------------------ the network
    @property
    def secret_configured(self) -> bool:
        return self._secret is not None

    def start(self) -> None:
        """Join the lab's network (NetError if it cannot) and watch every station."""
        self._secret = lab_secret(self.options)
        self._session = open_session(self.options, "client")
        session = self._session
        self._handles = [
            session.declare_subscriber(f"{ROOT}/*/{STATUS_SUFFIX}", self._on_status),
            session.declare_subscriber(topic_key("*", CAMERA_IMAGE), self._on_thumbnail),
            session.liveliness().declare_subscriber(f"{ROOT}/*", self._on_token, history=True),
        ]

    def close(self) -> None:
        for handle in self._handles:
            try:
                handle.undeclare()
            except Exception:
                pass
        self._handles = []
        if self._session is not None:
            self._session.close()
            self._session = None

    def _payload(self, sample: Any) -> bytes | None:
        data = sample.payload.to_bytes()
        if len(data) > MAX_PAYLOAD_BYTES:
            self.drop(str(sample.key_expr), f"{len(data)} bytes (at most {MAX_PAYLOAD_BYTES})")
            return None
        return data

    def _on_status(self, sample: Any) -> None:
        key = str(sample.key_expr)
        data = self._payload(sample)
        if data is None:
            return
        try:
            status = decode("rhino.StationStatus", data)
        except RecordingError as exc:
            self.drop(key, str(exc))
            return
        problem = status_problem(status)
        if problem is not None:
            self.drop(key, problem)
            return
        if valid_station(status.station) is None or status.station != station_of_key(key):
            self.drop(key, f"a status naming station {visible_name(status.station)!r} on another station's key "
                           "or not a station name")
            return
        self.ingest_status(status)

    def _on_thumbnail(self, sample: Any) -> None:
        key = str(sample.key_expr)
        data = self._payload(sample)
        station = valid_station(station_of_key(key))
        if data is None or station is None:
            return
        try:
            frame = decode(IMAGE_SCHEMA, data)
        except RecordingError as exc:
            self.drop(key, str(exc))
            return
        self.ingest_thumbnail(station, frame.image_bgr)

    def _on_token(self, sample: Any) -> None:
        import zenoh

        station = valid_station(station_of_key(str(sample.key_expr)))
        if station is not None and str(sample.key_expr) == f"{ROOT}/{station}":
            self.mark_liveliness(station, sample.kind == zenoh.SampleKind.PUT)

    def estop(self, station: str | None) -> tuple[EstopReply, ...]:
        """Ask one station (or all, None) to e-stop; blocks up to ESTOP_TIMEOUT_S (not on the UI thread)."""
        if self._session is None:
            return (EstopReply(station or "all", False, "not connected to the lab's network"),)
        key = estop_key(station)
        request = make_request(self._secret, key, self.sender, time.time_ns())
        replies = []
        for reply in self._session.get(key, payload=request, timeout=ESTOP_TIMEOUT_S):
            if reply.ok is None:
                continue
            name = visible_name(station_of_key(str(reply.ok.key_expr)) or "?")
            text = visible(reply.ok.payload.to_bytes()[:4 * REPLY_MAX_CHARS].decode("utf-8", "replace"),
                           REPLY_MAX_CHARS)
            replies.append(EstopReply(name, text.startswith("stopped"), text))
        if not replies:
            replies.append(EstopReply(station or "all", False, "no answer (is the station on the network?)"))
        return tuple(sorted(replies, key=lambda r: r.station))

    def feed(self, station: str, publish: Callable[[str, Any], object]) -> Callable[[], None]:
        """Decode the station's topics and hand each to `publish(topic, message)` (a local
        bus's publish, for the read-only live view); returns the function that stops it."""
        schemas = {t.name: t.schema_name for t in TOPICS}

        def on_sample(sample: Any) -> None:
            key = str(sample.key_expr)
            topic = topic_of_key(key)
            if topic is None or topic not in schemas:
                return
            data = self._payload(sample)
            if data is None:
                return
            try:
                message = decode(schemas[topic], data)
            except RecordingError as exc:
                self.drop(key, str(exc))
                return
            publish(topic, message)

        if self._session is None:
            return lambda: None
        subscriber = self._session.declare_subscriber(f"{ROOT}/{station}/**", on_sample)
        return subscriber.undeclare


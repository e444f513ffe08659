"""The bus, live, to Foxglove: a WebSocket server (the Foxglove SDK) for `rhino-lab --live [PORT]`.

Every bus topic is a channel with the schema and the JSON the recording gets:
`recordings.schemas.schema_bytes` and `recordings.codec.encode` are the one
encoding path for both. The URDF of the active robot is served as the
parameter `/robot_description` (the 3D panel's URDF source "parameter", the
ROS convention) and as the asset `package://rhino_lab/robot.urdf` (source
"URL").

From a client, only two things are accepted: a point published on
`/rhino/target_point` (the tool goes there, through `LiveControls.target_point`)
and a call of the service `/rhino/estop` (`LiveControls.estop`). Any other
client publish is refused and logged on `/log` (once per advertised channel,
with a count); nothing of it reaches the bus.

Never stalling the robot: a bus callback only checks that a client is
subscribed and puts the envelope in a bounded queue (dropped and counted in
`dropped` when full); one thread encodes and hands the bytes to the SDK,
whose per-client backlog (`backlog`) drops a slow client's oldest message
rather than wait for it.

>>> parse_target_point(b'{"header": {"frame_id": "world"}, "point": {"x": 0.3, "y": -0.05, "z": 0.1}}')
(30.0, -5.0, 10.0)
>>> parse_target_point(b'{"x": 0.3, "y": 0, "z": 0.1}')
(30.0, 0.0, 10.0)
>>> parse_target_point(b'{"point": {"x": 1}}')
Traceback (most recent call last):
ValueError: a target point needs x, y and z in metres (a geometry_msgs/PointStamped or a foxglove.Point3 in JSON); got {"point": {"x": 1}}
"""

from __future__ import annotations

import json
import logging
import math
import queue
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from recordings.codec import DEFAULT_IMAGES, ImageOptions, encode
from recordings.errors import RecordingError
from recordings.schemas import SCHEMAS, schema_bytes
from rhino.config import RobotConfig
from rhino.topics.bus import LOG, Bus, Envelope, Subscription
from rhino.topics.messages import LogLine

_log = logging.getLogger(__name__)

DEFAULT_PORT = 8765
DEFAULT_HOST = "127.0.0.1"
TARGET_POINT = "/rhino/target_point"
ESTOP_SERVICE = "/rhino/estop"
ROBOT_DESCRIPTION = "/robot_description"
URDF_ASSET = "package://rhino_lab/robot.urdf"
LOG_NAME = "live"
CM_PER_M = 100.0
_STOP = object()


class LiveError(RecordingError):
    """The live server cannot start (the port is taken, the host is not ours, no SDK)."""


@dataclass(frozen=True)
class LiveControls:
    """What a client may do to the arm: None refuses it (a command with no arm to move).

    `target_point(x_cm, y_cm, z_cm)` returns what it did or why not (for the log);
    `estop()` stops the arm as ctrl+e does.
    """

    target_point: Callable[[float, float, float], str] | None = None
    estop: Callable[[], None] | None = None


def parse_target_point(data: bytes) -> tuple[float, float, float]:
    """A client's point (metres, world frame) as (x, y, z) cm; ValueError says what is wrong."""
    try:
        d = json.loads(data)
        p = d.get("point", d) if isinstance(d, dict) else None
        xyz = tuple(float(p[k]) for k in ("x", "y", "z"))  # type: ignore[index]
        if not all(math.isfinite(v) for v in xyz):
            raise ValueError
    except (ValueError, TypeError, KeyError, AttributeError):
        shown = data[:120].decode("utf-8", "replace")
        raise ValueError("a target point needs x, y and z in metres (a geometry_msgs/PointStamped or a "
                         f"foxglove.Point3 in JSON); got {shown}") from None
    return (xyz[0] * CM_PER_M, xyz[1] * CM_PER_M, xyz[2] * CM_PER_M)


class LiveServer:
    """Serves `bus` on ws://host:port (port 0: a free one, then see `.port`) until `stop()`."""

    def __init__(self, bus: Bus, config: RobotConfig, *, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                 controls: LiveControls = LiveControls(), images: ImageOptions = DEFAULT_IMAGES,
                 queue_limit: int = 512, backlog: int = 256) -> None:
        from rhino.model.urdf import urdf_text

        self.bus, self.host, self.requested_port = bus, host, port
        self.controls, self.images = controls, images
        self.urdf = urdf_text(config)
        self.backlog = backlog
        self._queue: queue.Queue = queue.Queue(maxsize=queue_limit)
        self._channels: dict[str, Any] = {}
        self._client_topics: dict[tuple[int, int], str] = {}
        self._refused: dict[tuple[int, int], int] = {}
        self._lock = threading.Lock()
        self._server: Any = None
        self._context: Any = None
        self._thread: threading.Thread | None = None
        self._sub: Subscription | None = None
        self.sent = 0
        self.dropped = 0
        self.failed_encodes = 0

    # ------------------------------------------------------------------ control
    @property
    def port(self) -> int:
        return self._server.port if self._server is not None else self.requested_port

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    def start(self) -> LiveServer:
        """Open the port, advertise every topic, subscribe to the bus. Raises LiveError."""
        try:
            import foxglove
            from foxglove.websocket import Capability, Service, ServiceSchema
        except ImportError as exc:  # pragma: no cover - a main dependency
            raise LiveError(f"--live needs the Foxglove SDK (pip install foxglove-sdk): {exc}") from None
        # Ours alone (nothing else logs to these clients); kept: the channels die with it.
        self._context = context = foxglove.Context()
        try:
            self._server = foxglove.start_server(
                name="rhino-lab", host=self.host, port=self.port, context=context,
                capabilities=[Capability.ClientPublish, Capability.Services, Capability.Parameters],
                supported_encodings=["json"], server_listener=_Listener(self),
                services=[Service(ESTOP_SERVICE, schema=ServiceSchema("rhino.EStop"), handler=self._estop_call)],
                asset_handler=self._asset, message_backlog_size=self.backlog,
            )
        except Exception as exc:  # the SDK raises a plain RuntimeError for a taken port or a bad host
            why = str(exc).removeprefix("FoxgloveError: ")
            raise LiveError(f"cannot serve Foxglove on {self.host}:{self.requested_port}: {why} "
                            "(give --live PORT with a free port, or --live-host HOST with an address of this "
                            "machine)") from None
        for topic in self.bus.topics:
            name = topic.schema_name
            schema = foxglove.Schema(name=name, encoding="jsonschema",
                                     data=schema_bytes(name) if name in SCHEMAS else b"{}")
            self._channels[topic.name] = foxglove.Channel(topic.name, message_encoding="json", schema=schema,
                                                          context=context)
        self._thread = threading.Thread(target=self._run, name="live-server", daemon=True)
        self._thread.start()
        self._sub = self.bus.subscribe_all(self.put)
        return self

    def stop(self) -> None:
        """Close the port and the thread (idempotent)."""
        if self._sub is not None:
            self._sub.close()
            self._sub = None
        if self._thread is not None:
            self._queue.put(_STOP)
            self._thread.join(timeout=5)
            self._thread = None
        if self._server is not None:
            self._server.stop()
            self._server = None
        for channel in self._channels.values():
            channel.close()
        self._channels.clear()
        self._context = None

    def __enter__(self) -> LiveServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # ------------------------------------------------------------- serving
    def put(self, env: Envelope, force: bool = False) -> None:
        """A bus callback (the publisher's thread): queue the envelope if a client wants it; never blocks."""
        channel = self._channels.get(env.topic)
        if channel is None or not (force or channel.has_sinks()):
            return
        try:
            self._queue.put_nowait(env)
        except queue.Full:
            self.dropped += 1

    def _run(self) -> None:
        while (env := self._queue.get()) is not _STOP:
            channel = self._channels.get(env.topic)
            if channel is None:
                continue
            try:
                data = encode(self.bus.topic(env.topic).schema_name, env.message, env.log_time_ns, self.images)
                channel.log(data, log_time=env.log_time_ns)
                self.sent += 1
            except Exception:  # one bad message must not end the serving
                self.failed_encodes += 1
                _log.exception("live: cannot serve a message on %s", env.topic)

    def subscribed(self, topic: str) -> None:
        """A client subscribed: give it the topic's latest message (a scene, a calibration,
        published only when they change, would otherwise wait for the next change)."""
        latest = self.bus.latest(topic) if topic in self._channels else None
        if latest is not None:
            self.put(latest, force=True)

    # ------------------------------------------------------------- the URDF
    def _asset(self, uri: str) -> bytes | None:
        return self.urdf.encode() if uri == URDF_ASSET else None

    def parameters(self, names: list[str]) -> list:
        from foxglove import Parameter

        if names and ROBOT_DESCRIPTION not in names:
            return []
        return [Parameter(ROBOT_DESCRIPTION, value=self.urdf)]

    # ------------------------------------------------------------- from clients
    def log(self, text: str, level: str = "info") -> None:
        self.bus.publish(LOG, LogLine(text, level, LOG_NAME))

    def advertised(self, client_id: int, channel_id: int, topic: str) -> None:
        with self._lock:
            self._client_topics[(client_id, channel_id)] = topic
        if topic != TARGET_POINT:
            self._refuse(client_id, channel_id, topic)

    def unadvertised(self, client_id: int, channel_id: int) -> None:
        with self._lock:
            topic = self._client_topics.pop((client_id, channel_id), None)
            refused = self._refused.pop((client_id, channel_id), 0)
        if refused > 1:
            self.log(f"Foxglove client {client_id}: refused {refused} messages on {topic}", "warning")

    def _refuse(self, client_id: int, channel_id: int, topic: str) -> None:
        with self._lock:
            count = self._refused.get((client_id, channel_id), 0)
            self._refused[(client_id, channel_id)] = count + 1
        if count == 0:
            self.log(f"Foxglove client {client_id}: refused its publish on {topic}: a client may publish only "
                     f"on {TARGET_POINT} (and call {ESTOP_SERVICE}); nothing of it reaches the bus", "warning")

    def client_message(self, client_id: int, channel_id: int, data: bytes) -> None:
        with self._lock:
            topic = self._client_topics.get((client_id, channel_id), f"an unadvertised channel {channel_id}")
        if topic != TARGET_POINT:
            self._refuse(client_id, channel_id, topic)
            return
        try:
            x_cm, y_cm, z_cm = parse_target_point(data)
        except ValueError as exc:
            self.log(f"Foxglove client {client_id}: {TARGET_POINT} refused: {exc}", "warning")
            return
        if self.controls.target_point is None:
            self.log(f"Foxglove client {client_id}: {TARGET_POINT} refused: this command moves no arm on request",
                     "warning")
            return
        outcome = self.controls.target_point(x_cm, y_cm, z_cm)
        self.log(f"Foxglove client {client_id}: {outcome}", "warning" if "refused" in outcome else "info")

    def _estop_call(self, request) -> bytes:
        if self.controls.estop is None:
            self.log(f"Foxglove client {request.client_id}: e-stop refused: no arm in this command", "warning")
            raise RuntimeError("no arm to stop in this command")
        self.controls.estop()
        self.log(f"Foxglove client {request.client_id}: E-STOP: every motor halted", "error")
        return json.dumps({"estopped": True}).encode()


class _Listener:
    """The SDK's callbacks (its threads), passed on to the server; each must return quickly."""

    def __init__(self, server: LiveServer) -> None:
        self.server = server

    def on_subscribe(self, client, channel) -> None:
        self.server.subscribed(channel.topic)

    def on_unsubscribe(self, client, channel) -> None:
        return None

    def on_client_advertise(self, client, channel) -> None:
        self.server.advertised(client.id, channel.id, channel.topic)

    def on_client_unadvertise(self, client, client_channel_id: int) -> None:
        self.server.unadvertised(client.id, client_channel_id)

    def on_message_data(self, client, client_channel_id: int, data: bytes) -> None:
        try:
            self.server.client_message(client.id, client_channel_id, bytes(data))
        except Exception:  # a callback that raises would only be logged by the SDK; say what it was
            _log.exception("live: a client message failed")

    def on_get_parameters(self, client, param_names, request_id=None) -> list:
        return self.server.parameters(list(param_names))

    def on_set_parameters(self, client, parameters, request_id=None) -> list:
        self.server.log(f"Foxglove client {client.id}: refused setting parameters "
                        f"{', '.join(p.name for p in parameters)}: they are read-only", "warning")
        return self.server.parameters([])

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

Who may connect, who may move the arm (issue 25): the handshake's Origin is
checked by `app.network.live_door.Door` before the SDK sees it (any web page may
open a WebSocket to localhost). Moving the arm is off unless the user turns it
on (`control=True`, `--live-control`, or `token`, `--live-token TOKEN`: only a
client whose URL has ?token=TOKEN): watching stays open; a client that did not
come through the door never moves the arm. A target point is read
strictly (`app.network.live_targets`) and only the latest waits (a one-slot
mailbox, one thread moving the arm, a move at a time); when the client that sent
it leaves, its waiting target is dropped and its move under way is stopped
(`LiveControls.stop_motion`: the motion halts, not an e-stop), as a robotics
user expects of a commanding client that went away. The e-stop is open to every
client: stopping is always safe. What a client names (topics, parameters) is
logged through `rhino.text.visible`, and each client's lines through a
`rhino.text.LineBudget`, a later line saying how many were dropped.

Never stalling the robot: a bus callback only checks that a client is
subscribed and puts the envelope in a bounded queue (dropped and counted in
`dropped` when full); one thread encodes and hands the bytes to the SDK,
whose per-client backlog (`backlog`) drops a slow client's oldest message
rather than wait for it.

>>> control_mode(False)
'watch only: moving the arm from a client is off (start with --live-control to allow it)'
"""

from __future__ import annotations

import concurrent.futures
import json
import logging
import queue
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from dataclasses import dataclass
from typing import Any

from app.network.live_door import DOOR_CHANNEL_ID, DOOR_TOPIC_PREFIX, Door, parse_origin
from app.network.live_targets import TargetMailbox, parse_target_point
from recordings.codec import DEFAULT_IMAGES, ImageOptions, encode
from recordings.errors import RecordingError
from recordings.schemas import SCHEMAS, schema_bytes
from rhino.config import RobotConfig
from rhino.text import LINE_MAX_CHARS, LineBudget, visible, visible_name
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
CONTROL_OPTION = "--live-control"
TOKEN_OPTION = "--live-token"
CONTROL_OFF = f"moving the arm from a client is off; start with {CONTROL_OPTION}"
TOKEN_NEEDED = f"moving the arm needs the {TOKEN_OPTION}: connect with ?token=TOKEN in the URL"
MAX_CHANNELS_PER_CLIENT = 1000  # remembered per client; a flood of advertisements costs no more memory
_STOP = object()


class LiveError(RecordingError):
    """The live server cannot start (the port is taken, the host is not ours, no SDK)."""


def control_mode(control: bool, token: bool = False) -> str:
    """Who may move the arm, in words, for the start of a session."""
    if token:
        return (f"control by token ({TOKEN_OPTION}): a client that connects with ?token=TOKEN in its URL "
                "may move the arm, others watch; every client may e-stop")
    if control:
        return (f"control on ({CONTROL_OPTION}): a client on an allowed origin may move the arm "
                f"({TARGET_POINT}); every client may e-stop")
    return f"watch only: moving the arm from a client is off (start with {CONTROL_OPTION} to allow it)"


@dataclass(frozen=True)
class LiveControls:
    """What a client may do to the arm: None refuses it (a command with no arm to move).

    `target_point(x_cm, y_cm, z_cm)` returns what it did or why not (for the log) and the
    move's Future (None if refused); `stop_motion()` halts a move (its client left);
    `estop()` stops the arm as ctrl+e does.
    """

    target_point: Callable[[float, float, float], tuple[str, Future | None]] | None = None
    stop_motion: Callable[[], None] | None = None
    estop: Callable[[], None] | None = None


class LiveServer:
    """Serves `bus` on ws://host:port (port 0: a free one, then see `.port`) until `stop()`.

    `control`: a client may move the arm (else watch only); `token`: only a client that
    presents it may (whatever `control`); `origins`: web origins allowed besides Foxglove's
    and localhost's; `budget`: each client's log-line rate.
    """

    def __init__(self, bus: Bus, config: RobotConfig, *, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                 controls: LiveControls = LiveControls(), images: ImageOptions = DEFAULT_IMAGES,
                 queue_limit: int = 512, backlog: int = 256, control: bool = False,
                 origins: Sequence[str] = (), token: str | None = None,
                 budget: LineBudget | None = None) -> None:
        from rhino.model.urdf import urdf_text

        self.bus, self.host, self.requested_port = bus, host, port
        self.controls, self.images = controls, images
        self.control = control
        self.token = token or None
        self.origins = tuple(parse_origin(o) for o in origins)
        self.urdf = urdf_text(config)
        self.backlog = backlog
        self.budget = budget or LineBudget()
        self.targets = TargetMailbox()
        self._queue: queue.Queue = queue.Queue(maxsize=queue_limit)
        self._channels: dict[str, Any] = {}
        self._client_topics: dict[tuple[int, int], str] = {}
        self._channel_counts: dict[int, int] = {}
        self._refused: dict[tuple[int, int], int] = {}
        self._door_topics: dict[str, int | None] = {}  # a passed connection's secret -> its SDK client
        self._vetted: set[int] = set()  # clients that came through the door
        self._token_topics: set[str] = set()  # passed connections that presented the token
        self._token_holders: set[int] = set()
        self._told_off: set[int] = set()  # clients told once that control is off
        self._refused_origins: set[str] = set()
        self._moving: tuple[int, Future] | None = None
        self._lock = threading.Lock()
        self._server: Any = None
        self._door: Door | None = None
        self._context: Any = None
        self._thread: threading.Thread | None = None
        self._mover: threading.Thread | None = None
        self._closing = False
        self._sub: Subscription | None = None
        self.sent = 0
        self.dropped = 0
        self.failed_encodes = 0
        self.moves_started = 0

    # ------------------------------------------------------------------ control
    @property
    def port(self) -> int:
        return self._door.port if self._door is not None else self.requested_port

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
            # The SDK on a free port of this machine only; clients come through the door.
            self._server = foxglove.start_server(
                name="rhino-lab", host="127.0.0.1", port=0, context=context,
                capabilities=[Capability.ClientPublish, Capability.Services, Capability.Parameters],
                supported_encodings=["json"], server_listener=_Listener(self),
                services=[Service(ESTOP_SERVICE, schema=ServiceSchema("rhino.EStop"), handler=self._estop_call)],
                asset_handler=self._asset, message_backlog_size=self.backlog,
            )
            self._door = Door(self.host, self.requested_port, self._server.port, origins=self.origins,
                              token=self.token, on_pass=self._passed, on_refused=self._refused_origin, on_close=self._door_closed)
        except Exception as exc:  # the SDK and the socket say a taken port or a bad host in their words
            why = str(exc).removeprefix("FoxgloveError: ")
            if self._server is not None:
                self._server.stop()
                self._server = None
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
        self._mover = threading.Thread(target=self._move_targets, name="live-targets", daemon=True)
        self._mover.start()
        self._sub = self.bus.subscribe_all(self.put)
        self.log(f"Foxglove: serving on {self.url}; {control_mode(self.control, self.token is not None)}")
        return self

    def stop(self) -> None:
        """Close the port and the threads (idempotent)."""
        self._closing = True
        self.targets.close()
        if self._sub is not None:
            self._sub.close()
            self._sub = None
        if self._door is not None:
            self._door.stop()
            self._door = None
        if self._thread is not None:
            self._queue.put(_STOP)
            self._thread.join(timeout=5)
            self._thread = None
        if self._mover is not None:
            self._mover.join(timeout=5)
            self._mover = None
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

    # ------------------------------------------------------------- the log
    def log(self, text: str, level: str = "info") -> None:
        self.bus.publish(LOG, LogLine(text, level, LOG_NAME))

    def client_log(self, client_id: int, text: str, level: str = "info") -> bool:
        """A line about one client, if its budget admits it (the first admitted after a
        refusal says how many were dropped); True if written."""
        source = f"client {client_id}"
        with self._lock:
            if not self.budget.admit(source):
                return False
            dropped = self.budget.take_dropped(source)
        more = f" ({dropped} earlier lines about this client dropped)" if dropped else ""
        self.log(visible(f"Foxglove client {client_id}: {text}", LINE_MAX_CHARS - len(more)) + more, level)
        return True

    # ------------------------------------------------------------- the door
    def _passed(self, door_topic: str, holds_token: bool) -> None:
        with self._lock:
            self._door_topics[door_topic] = None
            if holds_token:
                self._token_topics.add(door_topic)

    def _refused_origin(self, reason: str) -> None:
        with self._lock:
            first = reason not in self._refused_origins and len(self._refused_origins) < 64
            self._refused_origins.add(reason)
        if first:  # once per origin: a page that retries costs no more lines
            self.log(visible(f"Foxglove: refused a connection (HTTP 403): {reason}"), "warning")

    def _door_closed(self, door_topic: str) -> None:
        with self._lock:
            client_id = self._door_topics.pop(door_topic, None)
            self._token_topics.discard(door_topic)
        if client_id is not None:
            self.client_left(client_id)

    def client_left(self, client_id: int) -> None:
        """Its waiting target is dropped and its move under way stopped; the log says so."""
        with self._lock:
            self._vetted.discard(client_id)
            self._token_holders.discard(client_id)
            self._told_off.discard(client_id)
            self._channel_counts.pop(client_id, None)
            moving = self._moving
            dropped_lines = self.budget.forget(f"client {client_id}")
        said = []
        if self.targets.drop(client_id):
            said.append("its waiting target point dropped")
        if moving is not None and moving[0] == client_id and not moving[1].done() \
                and self.controls.stop_motion is not None:
            try:
                self.controls.stop_motion()
                said.append("its move stopped")
            except Exception as exc:  # the robot already closed (the session ends): say it, go on
                said.append(f"its move not stopped: {visible(exc, 120)}")
        if dropped_lines:
            said.append(f"{dropped_lines} more lines about it dropped")
        if said:
            self.log(f"Foxglove client {client_id} left: {'; '.join(said)}", "warning")

    # ------------------------------------------------------------- from clients
    def advertised(self, client_id: int, channel_id: int, topic: str) -> None:
        if channel_id == DOOR_CHANNEL_ID and topic.startswith(DOOR_TOPIC_PREFIX):
            with self._lock:
                genuine = topic in self._door_topics and self._door_topics[topic] is None
                if genuine:
                    self._door_topics[topic] = client_id
                    self._vetted.add(client_id)
                    if topic in self._token_topics:
                        self._token_holders.add(client_id)
            if genuine:
                return
        with self._lock:
            known = self._channel_counts.get(client_id, 0)
            if known < MAX_CHANNELS_PER_CLIENT and (client_id, channel_id) not in self._client_topics:
                self._channel_counts[client_id] = known + 1
                self._client_topics[(client_id, channel_id)] = topic if topic == TARGET_POINT \
                    else visible_name(topic)
        if topic != TARGET_POINT:
            self._refuse(client_id, channel_id, visible_name(topic))

    def unadvertised(self, client_id: int, channel_id: int) -> None:
        with self._lock:
            topic = self._client_topics.pop((client_id, channel_id), None)
            refused = self._refused.pop((client_id, channel_id), 0)
            if topic is not None:
                self._channel_counts[client_id] = self._channel_counts.get(client_id, 1) - 1
        if refused > 1:
            self.client_log(client_id, f"refused {refused} messages on {topic}", "warning")

    def _refuse(self, client_id: int, channel_id: int, topic: str) -> None:
        with self._lock:
            count = self._refused.get((client_id, channel_id), 0)
            self._refused[(client_id, channel_id)] = count + 1
        if count == 0:
            self.client_log(client_id, f"refused its publish on {topic}: a client may publish only on "
                            f"{TARGET_POINT} (and call {ESTOP_SERVICE}); nothing of it reaches the bus", "warning")

    def client_message(self, client_id: int, channel_id: int, data: bytes) -> None:
        with self._lock:
            topic = self._client_topics.get((client_id, channel_id), f"an unadvertised channel {channel_id}")
            vetted = client_id in self._vetted
            holds_token = client_id in self._token_holders
        if topic != TARGET_POINT:
            self._refuse(client_id, channel_id, topic)
            return
        if not vetted:
            self.client_log(client_id, f"{TARGET_POINT} refused: it did not connect through {self.url} "
                            "(the origin check); nothing moved", "warning")
            return
        refusal = (TOKEN_NEEDED if self.token is not None and not holds_token
                   else CONTROL_OFF if self.token is None and not self.control else "")
        if refusal:
            with self._lock:
                tell = client_id not in self._told_off
                self._told_off.add(client_id)
            if tell:  # once per client: a client that keeps sending costs no more lines
                self.log(f"Foxglove client {client_id}: {refusal} (its {TARGET_POINT} moved nothing)", "warning")
            return
        if self.controls.target_point is None:
            self.client_log(client_id, f"{TARGET_POINT} refused: this command moves no arm on request", "warning")
            return
        try:
            xyz_cm = parse_target_point(data)
        except ValueError as exc:
            self.client_log(client_id, f"{TARGET_POINT} refused: {exc}; nothing moved", "warning")
            return
        self.targets.put(client_id, xyz_cm)

    def _move_targets(self) -> None:
        """The one thread that moves the arm to targets: the latest waiting, a move at a time."""
        replaced = 0
        while (got := self.targets.take()) is not None:
            client_id, (x_cm, y_cm, z_cm) = got
            try:
                target_point = self.controls.target_point
                assert target_point is not None  # a target is put only when there is one (frozen controls)
                outcome, move = target_point(x_cm, y_cm, z_cm)
            except Exception as exc:  # the robot closed under it: this thread must go on
                _log.exception("live: a target point failed")
                outcome, move = f"target point refused: {visible(exc, 120)}; nothing moved", None
            self.moves_started += move is not None
            if self.targets.replaced > replaced:
                outcome += f" (the latest: {self.targets.replaced - replaced} earlier targets replaced)"
                replaced = self.targets.replaced
            self.client_log(client_id, outcome, "warning" if move is None else "info")
            if move is None:
                continue
            with self._lock:
                self._moving = (client_id, move)
            while not move.done() and not self._closing:  # the next target waits for this move
                concurrent.futures.wait([move], timeout=0.5)
            with self._lock:
                self._moving = None

    def _estop_call(self, request) -> bytes:
        if self.controls.estop is None:
            self.client_log(request.client_id, "e-stop refused: no arm in this command", "warning")
            raise RuntimeError("no arm to stop in this command")
        self.controls.estop()  # always, even when its line is over the client's budget
        self.client_log(request.client_id, "E-STOP: every motor halted", "error")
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
        names = ", ".join(visible_name(p.name) for p in parameters[:10])
        self.server.client_log(client.id, f"refused setting parameters {names}: they are read-only", "warning")
        return self.server.parameters([])

    # The rest of the SDK's ServerListener, as its defaults do: nothing. The parameters never change
    # (no updates to subscribe to); the connection graph and playback are capabilities not offered.
    def on_parameters_subscribe(self, param_names) -> None:
        return None

    def on_parameters_unsubscribe(self, param_names) -> None:
        return None

    def on_connection_graph_subscribe(self) -> None:
        return None

    def on_connection_graph_unsubscribe(self) -> None:
        return None

    def on_playback_control_request(self, playback_control_request) -> None:
        return None

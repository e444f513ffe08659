"""The topic bus: typed, thread-safe publish/subscribe inside one process.

The app's stand-in for ROS topics (manual appendix B): producers publish
typed messages (`rhino.topics.messages`) on named topics, subscribers get an
`Envelope` (topic, message, log_time_ns) in the publisher's thread. The
recorder subscribes to everything; replay publishes from a file, so a
subscriber cannot tell live from replay.

>>> bus = Bus(clock_ns=lambda: 1_000)
>>> got = []
>>> sub = bus.subscribe(LOG, got.append)
>>> bus.publish(LOG, LogLine("hello"))
Envelope(topic='/log', message=LogLine(text='hello', level='info', name='rhino-lab', file='', line=0), log_time_ns=1000)
>>> got[0].message.text, bus.latest(LOG).log_time_ns
('hello', 1000)
>>> sub.close()
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from rhino.topics.messages import (
    ControllerCommand,
    EncoderState,
    FrameTransforms,
    JointStates,
    LogLine,
    PaneState,
    PendantEvent,
    PickPlaceOutcome,
    PickPlaceRequest,
    ProgramRun,
    RunListing,
    SimScene,
    SimWorld,
    ToolPose,
)
from rhino.topics.vision_messages import (
    CameraFrame,
    CameraIntrinsics,
    TableCalibration,
    TableHomography,
    VisionObjects,
)

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Topic:
    """One entry of the catalog: the name, the message type, the schema name in a recording.

    `schema_name` names a `foxglove.*` well-known schema where one fits, a
    `rhino.*` one otherwise; `recordings.schemas` holds the JSON schemas.
    """

    name: str
    message_type: type
    schema_name: str
    description: str


ENCODERS = "/rhino/encoders"
JOINT_STATES = "/robot/joint_states"
TF = "/tf"
TOOL_POSE = "/robot/tool_pose"
COMMAND = "/rhino/command"
PENDANT = "/rhino/pendant"
PROGRAM = "/rhino/program"
RUN_LISTING = "/rhino/run_listing"
SIM_WORLD = "/sim/world"
SIM_SCENE = "/sim/scene"
CAMERA_IMAGE = "/camera/image/compressed"
CAMERA_CALIBRATION = "/camera/calibration"
VISION_OBJECTS = "/vision/objects"
TABLE_CALIBRATION = "/vision/table_calibration"
TABLE_HOMOGRAPHY = "/vision/table_homography"
LOG = "/log"
PICK_PLACE_REQUEST = "/vision/pick_place"
PICK_PLACE_OUTCOME = "/rhino/pick_place"
PANE_STATE = "/app/pane_state"

TOPICS: tuple[Topic, ...] = (
    Topic(ENCODERS, EncoderState, "rhino.EncoderState", "controller counts and motor status A-F"),
    Topic(JOINT_STATES, JointStates, "foxglove.JointStates", "joint angles (radians in a recording)"),
    Topic(TF, FrameTransforms, "foxglove.FrameTransforms", "world, base and link frames"),
    Topic(TOOL_POSE, ToolPose, "foxglove.PoseInFrame", "the gripper's pose in the world frame"),
    Topic(COMMAND, ControllerCommand, "rhino.ControllerCommand", "every command sent to the controller"),
    Topic(PENDANT, PendantEvent, "rhino.PendantEvent", "teach-pendant key events"),
    Topic(PROGRAM, ProgramRun, "rhino.ProgramRun", "program runs: start, steps, end"),
    Topic(RUN_LISTING, RunListing, "rhino.RunListing", "the program's steps, a Hanoi run's blocks and bases"),
    Topic(SIM_WORLD, SimWorld, "rhino.SimWorld", "the simulator's ground truth"),
    Topic(SIM_SCENE, SimScene, "foxglove.SceneUpdate", "the table and blocks in 3D, when they change"),
    Topic(CAMERA_IMAGE, CameraFrame, "foxglove.CompressedImage", "camera frames (JPEG, PNG when captured)"),
    Topic(CAMERA_CALIBRATION, CameraIntrinsics, "foxglove.CameraCalibration", "camera intrinsics"),
    Topic(VISION_OBJECTS, VisionObjects, "rhino.VisionObjects", "objects found in a frame (labs 5-6)"),
    Topic(TABLE_CALIBRATION, TableCalibration, "rhino.TableCalibration", "pixel -> table calibration (lab 6)"),
    Topic(TABLE_HOMOGRAPHY, TableHomography, "rhino.TableHomography", "pixel -> table homography (lab 6)"),
    Topic(LOG, LogLine, "foxglove.Log", "log lines"),
    Topic(PICK_PLACE_REQUEST, PickPlaceRequest, "rhino.PickPlaceRequest",
          "a click as a world point: pick or place there (lab 6.4.3)"),
    Topic(PICK_PLACE_OUTCOME, PickPlaceOutcome, "rhino.PickPlaceOutcome",
          "what became of each pick or place request"),
    Topic(PANE_STATE, PaneState, "rhino.PaneState",
          "what a pane shows that no other topic carries (fields typed, modes, refusals)"),
)


def deliver(callbacks: Sequence[Callable[[Any], object]], event: Any, what: str) -> int:
    """Call each callback with `event`; one that raises is logged and the rest still run.

    The one policy for listeners and subscribers: returns how many failed.

    >>> def broken(e): raise ValueError(e)
    >>> got = []
    >>> deliver([broken, got.append], 7, "a test listener"), got
    (1, [7])
    """
    failed = 0
    for callback in callbacks:
        try:
            callback(event)
        except Exception:
            failed += 1
            _log.exception("%s failed", what)
    return failed


class BusError(Exception):
    """A publication the bus refuses: unknown topic or wrong message type."""


@dataclass(frozen=True)
class Envelope:
    """What a subscriber receives: the topic name, the message and its log time (ns)."""

    topic: str
    message: Any
    log_time_ns: int


Callback = Callable[[Envelope], object]


class Subscription:
    """A handle on one subscription; `close()` ends it (idempotent)."""

    def __init__(self, bus: Bus, topic: str | None, callback: Callback) -> None:
        self._bus = bus
        self.topic = topic
        self.callback = callback

    def close(self) -> None:
        self._bus._unsubscribe(self)

    def __enter__(self) -> Subscription:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def session_clock_ns() -> Callable[[], int]:
    """A clock in unix-epoch ns that never goes backwards (monotonic after the first read)."""
    start_unix_ns = time.time_ns()
    start_mono_ns = time.monotonic_ns()
    return lambda: start_unix_ns + (time.monotonic_ns() - start_mono_ns)


class Bus:
    """Publish/subscribe over a catalog of typed topics.

    Callbacks run in the publisher's thread, outside the bus lock, so a
    callback may publish or subscribe. A callback that raises is logged and
    counted in `callback_errors`; the other subscribers still get the message.
    """

    def __init__(
        self, topics: Iterable[Topic] = TOPICS, clock_ns: Callable[[], int] | None = None
    ) -> None:
        self._topics: dict[str, Topic] = {t.name: t for t in topics}
        self.clock_ns = clock_ns or session_clock_ns()
        self._lock = threading.Lock()
        self._subs: dict[str, tuple[Subscription, ...]] = {}
        self._all: tuple[Subscription, ...] = ()
        self._latest: dict[str, Envelope] = {}
        self.callback_errors = 0

    # ------------------------------------------------------------- catalog
    @property
    def topics(self) -> tuple[Topic, ...]:
        with self._lock:
            return tuple(self._topics.values())

    def topic(self, name: str) -> Topic:
        try:
            return self._topics[name]
        except KeyError:
            raise BusError(f"unknown topic {name!r}; known: {sorted(self._topics)}") from None

    def add_topic(self, topic: Topic) -> None:
        """Add a topic to the catalog; re-adding the same entry is a no-op."""
        with self._lock:
            old = self._topics.get(topic.name)
            if old is not None and old != topic:
                raise BusError(f"topic {topic.name!r} already exists with another type")
            self._topics[topic.name] = topic

    # ------------------------------------------------------------- publish
    def publish(self, topic: str, message: Any, log_time_ns: int | None = None) -> Envelope:
        """Deliver `message` to the topic's subscribers and to subscribe-all ones.

        `log_time_ns` defaults to the bus clock; replay passes the recorded time.
        """
        entry = self.topic(topic)
        if not isinstance(message, entry.message_type):
            raise BusError(
                f"{topic} carries {entry.message_type.__name__}, not {type(message).__name__}"
            )
        env = Envelope(topic, message, self.clock_ns() if log_time_ns is None else int(log_time_ns))
        with self._lock:
            self._latest[topic] = env
            targets = self._subs.get(topic, ()) + self._all
        self.callback_errors += deliver([sub.callback for sub in targets], env, f"subscriber of {topic}")
        return env

    # ----------------------------------------------------------- subscribe
    def subscribe(self, topic: str, callback: Callback, *, with_latest: bool = False) -> Subscription:
        """Call `callback(envelope)` for every message on `topic`.

        With `with_latest`, a late subscriber first gets the topic's latest message.
        """
        self.topic(topic)
        sub = Subscription(self, topic, callback)
        with self._lock:
            self._subs[topic] = self._subs.get(topic, ()) + (sub,)
            latest = self._latest.get(topic)
        if with_latest and latest is not None:
            callback(latest)
        return sub

    def subscribe_all(self, callback: Callback) -> Subscription:
        """Call `callback(envelope)` for every message on every topic (the recorder)."""
        sub = Subscription(self, None, callback)
        with self._lock:
            self._all = self._all + (sub,)
        return sub

    def latest(self, topic: str) -> Envelope | None:
        """The last message published on `topic`, or None if there was none."""
        self.topic(topic)
        with self._lock:
            return self._latest.get(topic)

    def _unsubscribe(self, sub: Subscription) -> None:
        with self._lock:
            if sub.topic is None:
                self._all = tuple(s for s in self._all if s is not sub)
            else:
                self._subs[sub.topic] = tuple(s for s in self._subs.get(sub.topic, ()) if s is not sub)

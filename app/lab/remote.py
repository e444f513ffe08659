"""A station of the lab room, watched from the classroom: its panes live and read-only (issue 17).

`RemoteStation` is what the classroom hands the app: the station's name, the
function that starts its feed (the station's bus messages, decoded from the
network, handed to `publish(topic, message)` on the network's thread; it
returns the function that stops it) and the function that asks the station
to e-stop (it blocks up to about 2 s: call it off the UI thread). The app
never touches the network itself: it gets only these callables (in
production `app.network.classroom.ClassroomWatcher.feed` and `.estop`).

`RemoteService` stands where the `RobotService` stands in a live session, as
`ReplayService` does in a replay (the shared part is `BusRobot`,
app/lab/bus_robot.py): the station's messages go onto the app's own session bus,
the snapshots are rebuilt from `/rhino/encoders` and `/sim/world`, and every
robot action is refused, since a station never takes motion from the network.

>>> from rhino.config import load_default_config
>>> from rhino.topics.bus import Bus
>>> station = RemoteStation("bench3", lambda publish: (lambda: None), lambda: ())
>>> service = RemoteService(station, load_default_config(), Bus())
>>> service.position_text()
'station bench3 · live · read-only'
>>> service.jog("F", 10).exception()
WatchedOnly('bench3 is watched read-only from the classroom: nothing is sent to it')
>>> service.close()
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from app.lab.activity_log import LOG_PANE_NAME
from app.lab.bus_robot import BusRobot, ReadOnlyError
from rhino.config import RobotConfig
from rhino.topics.bus import Bus, BusError, Envelope

if TYPE_CHECKING:
    from app.network.classroom import EstopReply

_log = logging.getLogger(__name__)

Publish = Callable[[str, Any], object]


class WatchedOnly(ReadOnlyError):
    """A robot action asked for in the classroom's view of a station."""


@dataclass(frozen=True)
class RemoteStation:
    """One station to watch: its name, how to feed its messages, how to ask it to e-stop."""

    name: str
    start_feed: Callable[[Publish], Callable[[], None]]  # start_feed(publish) -> stop
    estop: Callable[[], tuple[EstopReply, ...]]  # blocks (up to ~2 s): not on the UI thread


def estop_notice(reply: EstopReply) -> tuple[str, str]:
    """The notice's severity and text for a station's answer to the e-stop.

    >>> from app.network.classroom import EstopReply
    >>> estop_notice(EstopReply("bench3", True, "stopped bench3"))
    ('warning', 'bench3: stopped bench3')
    >>> estop_notice(EstopReply("bench3", False, "refused: no proof of the lab's secret"))
    ('error', "bench3: e-stop refused: no proof of the lab's secret")
    """
    if reply.accepted:
        return "warning", f"{reply.station}: {reply.text}"
    text = reply.text if reply.text.startswith("refused") else f"not confirmed: {reply.text}"
    return "error", f"{reply.station}: e-stop {text}"


class RemoteService(BusRobot):
    """The robot service's surface, fed by a station's messages from the network."""

    def __init__(self, station: RemoteStation, config: RobotConfig, bus: Bus) -> None:
        super().__init__(config, bus)
        self.station = station
        self._stop_feed: Callable[[], None] | None = None
        self._lock = threading.Lock()
        self.dropped = 0  # messages the bus refused (a topic or type this build does not know)
        self._pane_lines_seen = False

    @property
    def name(self) -> str:
        return self.station.name

    def _publish(self, topic: str, message: Any) -> None:
        """On the feed's thread: the station's message onto the app's bus."""
        try:
            self.bus.publish(topic, message)
        except BusError as exc:  # another version's topic: dropped, the view goes on
            self.dropped += 1
            _log.warning("station %s: dropped a message on %s: %s", self.name, topic, exc)

    def shows_log_line(self, envelope: Envelope) -> bool:
        """Whether a `/log` line is one the Log pane shows: the station's Log pane lines
        once it sent one (an app), else every line (a headless command's), as in a replay."""
        if envelope.message.name == LOG_PANE_NAME:
            self._pane_lines_seen = True
            return True
        return not self._pane_lines_seen

    def start(self) -> None:
        with self._lock:
            if self._stop_feed is None:
                self._stop_feed = self.station.start_feed(self._publish)

    def close(self) -> None:
        with self._lock:
            stop, self._stop_feed = self._stop_feed, None
        if stop is not None:
            try:
                stop()
            except Exception:  # the network's end going wrong must not keep the app from ending
                _log.exception("station %s: stopping its feed failed", self.name)
        super().close()

    def refusal(self) -> WatchedOnly:
        return WatchedOnly(f"{self.name} is watched read-only from the classroom: nothing is sent to it")

    def estop(self) -> None:
        """Nothing here: the screen asks the station (`ask_estop`, off the UI thread)."""

    def clear_estop(self) -> None:
        pass

    def stop_motion(self) -> None:
        pass

    def ask_estop(self) -> tuple[EstopReply, ...]:
        """Ask the station to e-stop and wait for its answers (blocks: not on the UI thread)."""
        return tuple(self.station.estop())

    def position_text(self) -> str:
        """What the header says in the robot's place."""
        return f"station {self.name} · live · read-only"

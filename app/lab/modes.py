"""What kind of session this is, chosen once: live, a replay, or a station watched from the classroom.

One object (`Mode`) answers what the app used to ask with `robot.replay is None`,
`robot.remote is not None` and `robot.watched is None` in 28 places:

- `may_act`: may this session move an arm (send anything to a controller)?
- `refusal(what)`: the words for an action it may not do ("" when it may);
- `records`: does this session record (a watched station records itself, a replay is a recording);
- `follows_bus`: do the panes follow recorded or remote messages (the Log pane's lines, the
  program and Hanoi runs, the panes' states) rather than the live session's own;
- `label(robot_label)`: what the header says in the robot's place;
- `estop()` / `clear_estop()`: what the e-stop does here, and what it says;
- `halts_here`: the e-stop key's input thread may halt a controller here (app/estop_key.py).

The mode holds the read-only service of a replay (`replay`) or a watched station (`remote`)
for the parts only that mode has (the replay's clock and timeline, the station's name).

>>> from rhino.config import load_default_config
>>> from rhino.topics.bus import Bus
>>> from app.lab.remote import RemoteService, RemoteStation
>>> station = RemoteService(RemoteStation("bench3", lambda publish: (lambda: None), lambda: ()),
...                         load_default_config(), Bus())
>>> mode = WatchedMode(station)
>>> mode.may_act, mode.records, mode.label("simulator")
(False, False, 'station bench3 · live · read-only')
>>> mode.refusal("reset scene")
'reset scene: bench3 is watched read-only from the classroom; nothing was changed'
>>> LiveMode(lambda: None).refusal("reset scene")
''
>>> station.close()
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, Protocol

from rhino.errors import RhinoError

if TYPE_CHECKING:
    from app.lab.remote import RemoteService
    from app.lab.replay import ReplayService
    from rhino.tasks.snapshots import RobotLink as RobotSurface

ModeKind = Literal["live", "replay", "watched"]
Notices = tuple[tuple[str, str], ...]  # (severity, text) each


@dataclass(frozen=True)
class EstopOutcome:
    """What an e-stop did here: `halted_here` (a live controller was halted: the session
    recorded its marker, the Log says so) or else a notice (`text`, `severity`)."""

    halted_here: bool
    text: str
    severity: str = "error"
    timeout_s: float = 5.0  # how long its notice stays up


class Mode(Protocol):
    kind: ModeKind
    may_act: bool
    records: bool
    follows_bus: bool
    halts_here: bool
    replay: ReplayService | None
    remote: RemoteService | None

    def refusal(self, what: str) -> str: ...
    def refuse(self, what: str) -> None: ...
    def label(self, robot_label: str) -> str: ...
    def estop(self, on_answers: Callable[[Notices], None] | None = None) -> EstopOutcome: ...
    def clear_estop(self) -> str: ...


class LiveMode:
    """A controller (or the simulator) behind a `RobotService`: every action goes to it."""

    kind: ModeKind = "live"
    may_act = True
    records = True
    follows_bus = False
    halts_here = True
    replay: ReplayService | None = None
    remote: RemoteService | None = None

    def __init__(self, service: Callable[[], RobotSurface | None]) -> None:
        self._service = service  # looked up each time: a connect replaces the service

    def refusal(self, what: str) -> str:
        return ""

    def refuse(self, what: str) -> None:
        """Nothing is refused live."""

    def label(self, robot_label: str) -> str:
        return robot_label

    def estop(self, on_answers: Callable[[Notices], None] | None = None) -> EstopOutcome:
        service = self._service()
        if service is not None:
            service.estop()
        return EstopOutcome(True, "E-STOP: every motor halted")

    def clear_estop(self) -> str:
        service = self._service()
        if service is not None and service.estopped:
            service.clear_estop()
            return "e-stop cleared"
        return ""


class _ReadOnly:
    """What a replay and a station watched share: nothing moves here, nothing is recorded here,
    the panes follow the bus, and the read-only service refuses and labels (`_watched`)."""

    may_act = False
    records = False
    follows_bus = True
    halts_here = False
    _watched: ReplayService | RemoteService

    def refuse(self, what: str) -> None:
        """`what` refused as a robot action is (a failed `ActionEvent` the app notifies)."""
        self._watched.refuse(what)

    def label(self, robot_label: str) -> str:
        return self._watched.position_text()


class ReplayMode(_ReadOnly):
    """A recording shown in the robot's place: nothing is sent, nothing recorded; the e-stop pauses it."""

    kind: ModeKind = "replay"
    remote: RemoteService | None = None

    def __init__(self, replay: ReplayService) -> None:
        self.replay: ReplayService | None = replay
        self._replay = self._watched = replay

    def refusal(self, what: str) -> str:
        return f"{what}: a replay shows the recorded scene; nothing can be changed"

    def estop(self, on_answers: Callable[[Notices], None] | None = None) -> EstopOutcome:
        self._replay.estop()  # a replay's e-stop pauses it (nothing moves anyway)
        return EstopOutcome(False, "replay paused (e-stop)", "information")

    def clear_estop(self) -> str:
        return ""


class WatchedMode(_ReadOnly):
    """A station of the lab room watched from the classroom: live, read-only; its e-stop asks the station."""

    kind: ModeKind = "watched"
    replay: ReplayService | None = None

    def __init__(self, remote: RemoteService) -> None:
        self.remote: RemoteService | None = remote
        self._remote = self._watched = remote

    @property
    def name(self) -> str:
        return self._remote.name

    def refusal(self, what: str) -> str:
        return f"{what}: {self._remote.name} is watched read-only from the classroom; nothing was changed"

    def estop(self, on_answers: Callable[[Notices], None] | None = None) -> EstopOutcome:
        """Ask the station to stop, off this thread (up to about 2 s); `on_answers` gets its answers."""
        from app.lab.remote import estop_notice

        remote = self._remote

        def ask() -> None:
            notices: Notices
            try:
                notices = tuple(estop_notice(reply) for reply in remote.ask_estop())
            except Exception as exc:  # noqa: BLE001 - the network's side failing: said, never a crash
                notices = (("error", f"{remote.name}: e-stop not sent: {exc}"),)
            if not notices:
                notices = (("error", f"{remote.name}: e-stop: no answer (is the station on the network?)"),)
            if on_answers is not None:
                on_answers(notices)

        threading.Thread(target=ask, name=f"estop {remote.name}", daemon=True).start()
        return EstopOutcome(False, f"E-STOP: asking {remote.name} to stop...", "warning", timeout_s=3.0)

    def clear_estop(self) -> str:
        return (f"the e-stop clears only at the station: press the clear key on {self._remote.name}'s "
                "own screen")


class Refused(RhinoError):
    """A session command that may not run now (the text says why; nothing moved)."""


__all__ = ["EstopOutcome", "LiveMode", "Mode", "ModeKind", "Refused", "ReplayMode", "WatchedMode"]

"""The rhino-lab app shell: header, panes, e-stop, log, help and the palette.

Threads never touch widgets: the robot service's events arrive as messages
(`post_message` is thread-safe) and the handlers here pass them down.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from textual import on
from textual.app import App, ComposeResult
from textual.binding import Binding
from textual.message import Message
from textual.widgets import Footer, RichLog, Static, TabbedContent, TabPane, Tabs

from app import keymap
from app.commands import RhinoCommands
from app.main import AppSettings
from app.panes.kinematics import MoveToAngles
from app.panes.pendant import PendantPane, PendantRequest, ProgramList
from app.panes.registry import PANES
from app.robot_actions import PlayerUpdate, RobotActions
from app.screens.help import HelpScreen
from app.session import SessionBus
from app.vision_actions import VisionActions
from app.widgets.header import SessionHeader
from rhino.config import RobotConfig
from rhino.controller import Controller
from rhino.service import ActionEvent, RobotSnapshot

# Snapshots arrive at the poll rate; the screen is redrawn at most this often.
REFRESH_S = 0.02
NOTICE_REPEAT_S = 3.0
# Notification titles a student can read (the log keeps the error's type).
ERROR_TITLES = {
    "MotorStalled": "Motor stalled",
    "LimitRefused": "Refused: joint limit",
    "DeviceLost": "Controller lost",
    "ProtocolError": "Garbled reply",
    "Timeout": "No answer",
    "EStopActive": "E-stop is on",
    "ReplayOnly": "Replay: no robot",
    "Stopped": "Stopped",
}


@dataclass
class RobotUpdate(Message):
    """A snapshot from the robot service thread."""

    snapshot: RobotSnapshot


@dataclass
class RobotEvent(Message):
    """An action event from the robot service thread."""

    event: ActionEvent


class RhinoLabApp(RobotActions, VisionActions, App[None]):
    CSS_PATH = "rhino_app.tcss"
    TITLE = "rhino-lab"
    COMMANDS = App.COMMANDS | {RhinoCommands}
    BINDINGS = [
        Binding(keymap.ESTOP_KEY, "estop", "E-STOP", priority=True),
        Binding(keymap.ESTOP_CLEAR_KEY, "clear_estop", "Clear e-stop", priority=True),
        Binding("question_mark", "help", "Help"),
        *(Binding(f"f{n}", f"show_pane_number({n})", f"pane {n}", show=False) for n in range(1, 10)),
        Binding("ctrl+q", "quit", "Quit", priority=True),
        Binding("ctrl+t", "replay('toggle')", "Replay play/pause", show=False),
        Binding("less_than_sign", "replay('slower')", "Replay slower", show=False),
        Binding("greater_than_sign", "replay('faster')", "Replay faster", show=False),
        Binding("ctrl+left", "replay('back')", "Replay -5 s", show=False),
        Binding("ctrl+right", "replay('forward')", "Replay +5 s", show=False),
        Binding("ctrl+n", "replay('step')", "Replay step", show=False),
    ]

    def __init__(
        self, config: RobotConfig, settings: AppSettings, controller: Controller | None,
        replay_path: Path | None = None,
    ) -> None:
        super().__init__()
        self.config = config
        self.settings = settings
        self.exit_message = ""
        self._refresh_timer = None
        self._last_refresh_s = 0.0
        self._shown: RobotSnapshot | None = None
        self.log_lines: list[str] = []
        self.log_stamp: Callable[[], str] = lambda: time.strftime("%H:%M:%S")
        self._last_notice: tuple[str, str] | None = None
        self._last_notice_s = 0.0
        self.session = SessionBus(config, settings.protocol)
        self.init_robot(controller, replay_path)
        self.init_program()

    # ------------------------------------------------------------ layout
    def compose(self) -> ComposeResult:
        label = self.replay.position_text() if self.replay else self.settings.robot_label
        yield SessionHeader(label, id="session-header")
        yield Static(
            f"E-STOP: every motor halted. Press {keymap.ESTOP_CLEAR_KEY} to clear.",
            id="estop-banner",
        )
        with TabbedContent(id="panes", initial=PANES[0].pane_id):
            for number, spec in enumerate(PANES, start=1):
                with TabPane(f"{spec.title} (F{number})", id=spec.pane_id):
                    yield spec.factory(self)
        yield Footer()

    def on_mount(self) -> None:
        self.query_one("#estop-banner").display = False
        # The tab bar takes no focus: F-keys switch panes, and Tab stays inside a pane.
        self.query_one(TabbedContent).query_one(Tabs).can_focus = False
        self.query_one(PendantPane).focus()
        if self.settings.record and self.replay is None:
            self.start_recording()
        if self.replay is not None:
            self.set_interval(0.25, self._show_replay_position)
        self.start_robot()
        self.start_camera()
        self.show_program()
        self.log_line(f"connected to {self.settings.robot_label}")

    def on_unmount(self) -> None:
        self.stop_camera()
        self.stop_robot()
        self.stop_recording()

    # ------------------------------------------------------------ replay
    def _show_replay_position(self) -> None:
        if self.replay is not None:
            self.query_one(SessionHeader).robot_label = self.replay.position_text()

    def action_replay(self, what: str) -> None:
        """Replay controls; in a live session they say how to replay."""
        if self.replay is None:
            self.notify("replay controls work when replaying: rhino-lab replay FILE")
            return
        if what == "toggle":
            self.replay.toggle_play()
        elif what == "slower":
            self.replay.change_rate(-1)
        elif what == "faster":
            self.replay.change_rate(+1)
        elif what == "back":
            self.replay.seek_by(-5.0)
        elif what == "forward":
            self.replay.seek_by(+5.0)
        elif what == "step":
            self.replay.step()
        self._show_replay_position()

    # ------------------------------------------------------------ recording
    def start_recording(self) -> None:
        if self.session.recording_path is not None:
            self.notify(f"already recording into {self.session.recording_path}")
            return
        for note in self.session.start_recording(self.settings.record_dir, self.settings.port_url or "simulator"):
            self.log_line(note)
            self.notify(note, severity="warning" if note.startswith(("not", "could")) else "information")
        path = self.session.recording_path
        self.query_one(SessionHeader).recording = str(path) if path else "not recording"
        if path:
            self.log_line(f"recording this session into {path}")

    def stop_recording(self) -> None:
        path = self.session.stop_recording()
        if path is not None:
            self.exit_message = f"rhino-lab: recorded this session in {path}"
            self.log_line(f"recording finished: {path}")
            if self.is_running:
                self.query_one(SessionHeader).recording = f"stopped ({path.name})"
                self.notify(f"recording saved: {path}")

    # ------------------------------------------------------------ messages from threads
    def robot_listener(self, event: object) -> None:
        """Runs on the service thread: turn events into messages."""
        if isinstance(event, RobotSnapshot):
            self.post_message(RobotUpdate(event))  # the service sends only changes
        elif isinstance(event, ActionEvent):
            self.post_message(RobotEvent(event))

    def on_robot_update(self, message: RobotUpdate) -> None:
        """Keep the newest snapshot; redraw at most every REFRESH_S (they come faster)."""
        self.latest = message.snapshot
        if self._refresh_timer is not None:
            return
        wait_s = self._last_refresh_s + REFRESH_S - time.monotonic()
        if wait_s <= 0:
            self.refresh_views()
        else:
            self._refresh_timer = self.set_timer(wait_s, self.refresh_views)

    def refresh_views(self) -> None:
        self._refresh_timer = None
        self._last_refresh_s = time.monotonic()
        snap = self.latest
        if snap is None or snap is self._shown or not self.is_running:
            return
        self._shown = snap
        main = self.screen_stack[0]
        for pane in main.query_one(TabbedContent).query(TabPane):
            for widget in pane.children:
                if hasattr(widget, "show_snapshot"):
                    widget.show_snapshot(snap)
        main.query_one(SessionHeader).estopped = snap.estopped
        main.query_one("#estop-banner").display = snap.estopped

    def on_robot_event(self, message: RobotEvent) -> None:
        event = message.event
        if event.phase == "failed":
            kind = event.error_type or "error"
            text = f"{event.name}: {event.error}"
            if kind == "MotorStalled":
                text += f". The counts may now be off: Go Hard Home ({keymap.HARD_HOME_KEY}) to recalibrate (lab 1, step 7)."
            self.log_line(f"[red]{event.name} failed ({kind}): {event.error}[/]")
            self.notify_once(text, title=ERROR_TITLES.get(kind, kind), severity="error", timeout=8)
        elif event.phase == "done" and not event.name.startswith("jog"):
            self.log_line(f"{event.name}: done")

    def notify_once(self, text: str, title: str, severity: str = "information", timeout: float = 5) -> None:
        """A notice, unless the same one went up in the last few seconds (a held key
        refused while the e-stop is on would otherwise stack a pile of them)."""
        now = time.monotonic()
        if self._last_notice == (text, title) and now - self._last_notice_s < NOTICE_REPEAT_S:
            return
        self._last_notice, self._last_notice_s = (text, title), now
        self.notify(text, title=title, severity=severity, timeout=timeout)

    def log_line(self, text: str, level: str = "info") -> None:
        self.log_lines.append(text)
        self.session.log(text, level)
        if self.screen_stack:  # empty while the app shuts down
            stamp = self.log_stamp()
            self.screen_stack[0].query_one("#log-pane", RichLog).write(f"[dim]{stamp}[/] {text}")

    # ------------------------------------------------------------ pane requests
    @on(PendantRequest)
    def _pendant_request(self, message: PendantRequest) -> None:
        self.handle_pendant(message)

    @on(PlayerUpdate)
    def _player_update(self, message: PlayerUpdate) -> None:
        self._show_player_state(message.state)

    @on(ProgramList.Edit)
    def _program_edit(self, message: ProgramList.Edit) -> None:
        self.edit_program(message.action, message.index, message.offset)

    @on(MoveToAngles)
    def _move_to_angles(self, message: MoveToAngles) -> None:
        self.move_to_angles(message.angles_deg, message.source)

    # ------------------------------------------------------------ app actions
    async def action_quit(self) -> None:
        """Quit; unsaved program steps are asked about first."""
        self.unless_unsaved(self.exit, "Quit")

    def action_help(self) -> None:
        self.push_screen(HelpScreen())

    def action_show_pane(self, pane: str) -> None:
        self.query_one(TabbedContent).active = pane
        self.focus_pane(pane)

    def action_show_pane_number(self, number: int) -> None:
        if 1 <= number <= len(PANES):
            self.action_show_pane(PANES[number - 1].pane_id)

    @on(TabbedContent.TabActivated)
    def _tab_activated(self, event: TabbedContent.TabActivated) -> None:
        self.focus_pane(event.pane.id or "")
        self.follow_camera_to_pane(event.pane.id or "")

    def focus_pane(self, pane: str) -> None:
        """Give the pane the keys: its chosen field, or the pane itself."""
        spec = next((p for p in PANES if p.pane_id == pane), None)
        if spec is None:
            return
        target = self.query_one(spec.focus) if spec.focus else self.query_one(f"#{pane}").children[0]
        if target.focusable:
            target.focus()
    def action_estop(self) -> None:
        self.estop()

    def action_clear_estop(self) -> None:
        self.clear_estop()

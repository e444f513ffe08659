"""The main screen: the header, the panes, the footer; redraw and routing.

Attributes go down, messages come up. The screen holds the lab session the
app made (app/lab/session.py) and hands the panes what they show
(`show_snapshot`, `show_program`, ...). Panes post requests (`PendantRequest`,
`MoveToAngles`, `HanoiPane.Run`, ...); the handlers here turn them into the
session's commands and show what they did.

Threads never touch widgets: the session's events (the robot service, the
program player, the Hanoi runner, pick and place) and the camera are turned
into messages to this screen (`app/screens/messages.py`, `_lab_event`), and
the handlers run on the UI thread. The Log pane follows the session's activity
log (`_activity_line`), so a wizard, which holds the session only, logs too.

State lives where it is used: the timeline and the plot own theirs
(app/widgets/timeline.py, joint_plot.py), the panes following a replay or a
station are driven by `followed` (app/screens/followed_panes.py), what was
published last is `published` (app/lab/published.py), the notices said once
`said` (app/screens/notices.py). The route mixins (app/screens/*_routes.py)
read only the members they declare, and textual's `Screen`.
"""

from __future__ import annotations

import threading
import time

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.screen import Screen
from textual.timer import Timer
from textual.widgets import Static, TabbedContent, TabPane, Tabs

from app import keymap
from app.lab.camera import CameraWorker
from app.lab.notes import note
from app.lab.published import PublishedStates
from app.lab.robot_link import failure_notice
from app.lab.session import (
    HanoiChanged,
    LabSession,
    PickAnswer,
    PickProgress,
    ProgramChanged,
    ProgramNote,
)
from app.panes.base import LogPane, Pane, PaneLog, PaneStateChanged
from app.panes.hanoi import HanoiPane
from app.panes.kinematics_fk import MoveToAngles
from app.panes.pendant import PendantPane
from app.panes.registry import PANES
from app.safe_text import shown, shown_name
from app.screens.followed_panes import FollowedPanes
from app.screens.hanoi_routes import HanoiRoutes
from app.screens.messages import (
    HanoiStateChanged,
    LogLineAdded,
    PickPlaceAnswer,
    PickPlaceUpdate,
    PlayerUpdate,
    RobotEvent,
    RobotUpdate,
)
from app.screens.notices import SaidOnce
from app.screens.pendant_routes import PendantRoutes
from app.screens.program_routes import ProgramFileRoutes
from app.screens.recording_routes import RecordingRoutes
from app.screens.remote_routes import RemoteEstopAnswered, RemoteRoutes
from app.screens.replay_routes import ReplayRoutes
from app.screens.timeline_routes import TimelineRoutes
from app.screens.vision_routes import VisionRoutes
from app.widgets.header import SessionHeader
from rhino.errors import RhinoError
from rhino.tasks.service import ActionEvent, RobotSnapshot
from rhino.text import visible_name
from rhino.topics.messages import RunListing

# Snapshots arrive at the poll rate; the screen is redrawn at most this often.
REFRESH_S = 0.02

class MainScreen(HanoiRoutes, PendantRoutes, ProgramFileRoutes, RecordingRoutes, RemoteRoutes, ReplayRoutes,
                 TimelineRoutes, VisionRoutes, Screen[None]):
    BINDINGS = [
        *(Binding(f"f{n}", f"show_pane_number({n})", f"pane {n}", show=False) for n in range(1, 10)),
        Binding("ctrl+t", "replay('toggle')", "Replay play/pause", show=False),
        Binding("less_than_sign", "replay('slower')", "Replay slower", show=False),
        Binding("greater_than_sign", "replay('faster')", "Replay faster", show=False),
        Binding(f"ctrl+left,{keymap.REPLAY_BACK_KEY}", "replay('back')", "Replay -5 s", show=False),
        Binding(f"ctrl+right,{keymap.REPLAY_FORWARD_KEY}", "replay('forward')", "Replay +5 s", show=False),
        Binding("ctrl+n", "replay('step')", "Replay step", show=False),
        Binding(keymap.EXPORT_WINDOW_KEY, "export_window", "Export window", show=False),
        Binding(keymap.WORLD_WIZARD_KEY, "open_wizard('world')", "World calibration", show=False),
        Binding(keymap.INTRINSICS_WIZARD_KEY, "open_wizard('intrinsics')", "Lens calibration", show=False),
        # The timeline and the plot (issue 15; app/screens/timeline_routes.py).
        Binding(keymap.TIMELINE_NEXT_KEY, "timeline_marker(1)", "Next marker", show=False),
        Binding(keymap.TIMELINE_PREVIOUS_KEY, "timeline_marker(-1)", "Previous marker", show=False),
        Binding(keymap.TIMELINE_ZOOM_IN_KEY, "timeline_zoom(0.5)", "Zoom in", show=False),
        Binding(keymap.TIMELINE_ZOOM_OUT_KEY, "timeline_zoom(2.0)", "Zoom out", show=False),
        Binding(keymap.PLOT_KEY, "toggle_plot", "Joint plot", show=False),
    ]

    def __init__(self, lab: LabSession) -> None:
        super().__init__()
        self.lab = lab
        # The session's parts, by name (the routes and the tests use them).
        self.robot = lab.robot
        self.programs = lab.programs
        self.activity = lab.activity
        self.session = lab.session_bus
        self.calibration = lab.calibration  # lab 6 (the handlers are in app/screens/vision_routes.py)
        self.panes: list[Pane] = []  # in tab order, as composed
        self.followed: FollowedPanes | None = None  # a replay's or a station's panes, made at mount
        self.published = PublishedStates(lab.session_bus)  # live: the listing and panes' states recorded
        self.said = SaidOnce()
        # The redraw's throttle (`on_robot_update`): this screen's own, read by no mixin.
        self._refresh_timer: Timer | None = None
        self._last_refresh_s = 0.0
        self._shown: RobotSnapshot | None = None
        self._ui_thread = threading.get_ident()  # the activity log's lines off it come as messages

    @property
    def camera(self) -> CameraWorker | None:
        """The session's camera worker (None: none runs)."""
        return self.lab.camera.worker

    # ------------------------------------------------------------ layout
    @property
    def active_bindings(self):
        """The app's keys first (Quit, E-STOP, Clear e-stop, Help): the footer lists them in this
        order, and a narrow terminal cuts the end of the footer, never the e-stop's key."""
        bindings = super().active_bindings
        app_keys = {key: b for key, b in bindings.items() if b.node is self.app}
        return {**app_keys, **{key: b for key, b in bindings.items() if key not in app_keys}}

    def compose(self) -> ComposeResult:
        self._take_width_class()
        yield SessionHeader(self.lab.label, id="session-header")
        yield Static(
            f"E-STOP: every motor halted. Press {keymap.ESTOP_CLEAR_KEY} to clear.",
            id="estop-banner",
        )
        with TabbedContent(id="panes", initial=PANES[0].pane_id):
            for number, spec in enumerate(PANES, start=1):
                with TabPane(f"{spec.title} (F{number})", id=spec.pane_id):
                    pane = spec.factory(self.robot.arm)
                    self.panes.append(pane)
                    yield pane
        yield from self.compose_timeline()

    def _take_width_class(self) -> None:
        """The width's class (-narrow, -normal, -wide) before the panes are composed: Textual would
        add it on the first resize and so restyle every widget once more (about 0.1 s of start)."""
        width = self.app.size.width
        if width <= 0:
            return  # no size yet: the first resize gives the class
        names = [name for _, name in self.app.HORIZONTAL_BREAKPOINTS or []]
        chosen = [name for at, name in sorted(self.app.HORIZONTAL_BREAKPOINTS or []) if width >= at][-1:]
        self.update_classes({name: name in chosen for name in names}, animate=False)

    def on_mount(self) -> None:
        # First: the Log pane shows every line logged from here on (the recording's, the connection's).
        self._ui_thread = threading.get_ident()
        self.activity.listen(self._activity_line)
        self.calibration.listen(self.calibration_in_use)
        self.query_one("#estop-banner").display = False
        # The tab bar takes no focus: F-keys switch panes, and Tab stays inside a pane.
        self.query_one(TabbedContent).query_one(Tabs).can_focus = False
        self.query_one(PendantPane).focus()
        settings, mode = self.robot.settings, self.lab.mode
        if settings.record and mode.records:
            self.start_recording()
        for pane in self.panes:  # each pane's own state from the start (a replay's seek back to it)
            pane.state_changed()
        if mode.follows_bus:  # before the clock (or the station's feed) starts: every message shown
            self.followed = FollowedPanes(mode, self.session.bus, self.post_message, log=self.query_one(LogPane),
                                          hanoi=self.query_one(HanoiPane), pendant=self.query_one(PendantPane),
                                          panes=self.panes)
        replay = mode.replay
        if replay is not None:
            self.set_interval(0.25, self.show_robot_label)
            self.watch_replay(replay)
            if replay.index.missing:
                self.notify(shown(replay.index.missing), title="replay", severity="warning", timeout=10)
        if mode.remote is not None:
            self.start_remote_view()  # a station watched from the classroom (app/screens/remote_routes.py)
        self.lab.listen(self._lab_event)
        self.start_camera()  # in a replay: the recorded frames, before the clock publishes them
        self.lab.start(open_pick_place=False)
        self.start_vision()  # after the recording started: it keeps the calibration
        self.show_program()
        if mode.kind != "replay":  # a replay's Log pane shows the recorded lines, nothing live
            self.log_line(f"connected to {shown(settings.robot_label)}")

    def on_unmount(self) -> None:
        if self.followed is not None:
            self.followed.close()
        self.stop_camera()

    def show_robot_label(self) -> None:
        self.query_one(SessionHeader).robot_label = self.lab.label

    # ------------------------------------------------------------ panes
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

    # ------------------------------------------------------------ the robot's thread -> redraw
    def _lab_event(self, event: object) -> None:
        """Runs on the thread the event happened on (the service's, a run's): a message for the UI
        thread. (After the screen closed it is dropped: nothing left to show it on.)"""
        if isinstance(event, RobotSnapshot):
            self.post_message(RobotUpdate(event))  # the service sends only changes
        elif isinstance(event, ActionEvent):
            self.post_message(RobotEvent(event))
        elif isinstance(event, ProgramChanged):
            self.post_message(PlayerUpdate(event.state))
        elif isinstance(event, ProgramNote):  # a grip that closed on nothing, the play going on
            self.post_message(PaneLog(f"[yellow]program: {shown(event.text)}[/]"))
        elif isinstance(event, HanoiChanged):
            self.post_message(HanoiStateChanged(event.state))
        elif isinstance(event, PickProgress):
            self.post_message(PickPlaceUpdate(event.progress))
        elif isinstance(event, PickAnswer):
            self.post_message(PickPlaceAnswer(event.outcome))

    def on_robot_update(self, message: RobotUpdate) -> None:
        """Keep the newest snapshot; redraw at most every REFRESH_S (they come faster)."""
        self.robot.latest = message.snapshot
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
        snap = self.robot.latest
        if snap is None or snap is self._shown or not self.is_running:
            return
        self._shown = snap
        for pane in self.panes:
            pane.show_snapshot(snap)
        self.query_one(SessionHeader).estopped = snap.estopped
        self.query_one("#estop-banner").display = snap.estopped

    def on_robot_event(self, message: RobotEvent) -> None:
        event = message.event
        if event.phase == "failed":
            title, text = failure_notice(event)
            self.log_line(f"[red]{shown(event.name)} failed ({shown_name(event.error_type or 'error')}): "
                          f"{shown(event.error)}[/]")
            self.notify_once(shown(text), title=visible_name(title), severity="error", timeout=8)  # a title is no markup
            if event.error_type == "MotorStalled" and self.lab.mode.may_act:
                self.query_one(PendantPane).show_slip(event.error)  # the Log names the action (a long move)
        elif event.phase == "done" and not event.name.startswith("jog"):
            self.log_line(f"{shown(event.name)}: done")
            if event.name == "hard home" and self.query_one(PendantPane).slip_text:
                self.query_one(PendantPane).show_slip("")
                self.log_line("the slip's warning is cleared: the hard home re-zeroed the counts")

    # ------------------------------------------------------------ notices and the log
    def notify_once(self, text: str, title: str, severity: str = "information", timeout: float = 5) -> None:
        """A notice, unless the same one went up in the last few seconds (a held key
        refused while the e-stop is on would otherwise stack a pile of them)."""
        if self.said.notice_due(text, title):
            self.notify(text, title=title, severity=severity, timeout=timeout)

    def log_line(self, text: str, level: str = "info") -> None:
        """A line for the session's Log (app/lab/notes.py: none kept in a replay or a station watched,
        whose Log pane shows the recorded or the station's lines; notices still say what happened now)."""
        note(self.lab, text, level)

    def _activity_line(self, line: str, level: str) -> None:
        """The activity log's listener: the Log pane writes each line (one added off the UI thread
        comes as a message: threads never touch widgets)."""
        if threading.get_ident() != self._ui_thread:
            self.post_message(LogLineAdded(line))
        elif self.is_running:  # not while the app shuts down
            self.query_one(LogPane).write_line(line)

    def on_log_line_added(self, message: LogLineAdded) -> None:
        if self.is_running:
            self.query_one(LogPane).write_line(message.line)

    @on(PaneLog)
    def _pane_log(self, message: PaneLog) -> None:
        self.log_line(message.text)

    @on(PaneStateChanged)
    def _pane_state(self, message: PaneStateChanged) -> None:
        """Live, recorded when it changed, so a replay shows it (app/lab/replay_feeds.py)."""
        if not self.lab.mode.follows_bus:
            self.published.pane_state(message.state)

    # ------------------------------------------------------------ e-stop
    def estop(self, sent: bool = False) -> None:
        """Halt every motor; `sent`: the key's input thread halted it already
        (app/estop_key.py), so it is only shown here (the session records it). A station
        watched is asked, off this thread; its answers are notified."""
        outcome = self.lab.estop(sent, on_answers=lambda notices: self.post_message(RemoteEstopAnswered(notices)))
        if outcome.halted_here:
            self.log_line("[b red]E-STOP[/]: every motor halted")
            self.notify("E-STOP: every motor halted", severity="error", timeout=5)
        else:
            self.notify(shown(outcome.text), severity=outcome.severity, timeout=outcome.timeout_s)

    def clear_estop(self) -> None:
        text = self.lab.clear_estop()
        if text and self.lab.mode.follows_bus:  # a station's e-stop clears there only
            self.notify(shown(text), title="E-STOP", severity="warning")
        elif text:
            self.log_line(text)
            self.notify(text)

    # ------------------------------------------------------------ connection
    def connect_port(self, url: str, protocol: str) -> None:
        try:
            self.lab.connect(url, protocol)
        except RhinoError as exc:
            self.notify(f"cannot connect to {shown(url)}: {shown(exc)}", severity="error", timeout=10)
            self.log_line(f"[red]connect to {shown(url)} failed: {shown(exc)}[/]")
            return
        self.show_robot_label()
        self.show_program()
        self.log_line(f"connected to {shown(self.robot.settings.robot_label)}")


    # ------------------------------------------------------------ the pendant and the program (lab 1)
    def show_program(self, listing: RunListing | None = None) -> None:
        """The program in the pane, and its listing recorded when it changed (`listing`:
        made already, by the load's thread)."""
        if self.followed is not None:
            self.followed.show_program()
            return
        program = self.programs.program
        self.query_one(PendantPane).show_program(program, self.programs.player_state)
        if not self.lab.mode.follows_bus:  # recorded, so a replay lists the steps the session listed
            self.published.program(program, listing)

    def show_loading(self, text: str) -> None:
        """A program file is being read (app/screens/program_routes.py)."""
        self.query_one(PendantPane).show_loading(text)

    # ------------------------------------------------------------ kinematics (labs 3 and 4)
    @on(MoveToAngles)
    def _move_to_angles(self, message: MoveToAngles) -> None:
        angles = ", ".join(f"{a:.2f}" for a in message.angles_deg)
        self.log_line(f"{message.source}: move to theta = ({angles})")
        self.lab.move_to_angles(message.angles_deg)

"""The classroom: one tile a station of the lab room, and the remote e-stop (issue 17).

`ClassroomApp(watcher).run()` shows the stations a `ClassroomWatcher` sees
and returns the name of the one the user opened (Enter on its tile, or a
click) or None when the user quits. The CLI loops classroom -> station view
-> classroom with one watcher, so an app is made anew each time around.

Refresh: the watcher's listener runs on a Zenoh thread and only posts a
message, at most one in flight (`_change_posted`); the UI thread then redraws
at most once a REDRAW_PERIOD_S (a later change waits on a timer), reads the
watcher's tiles once and hands each tile view its `StationTile`, which
redraws only the fields that changed. Every CHECK_LOST_PERIOD_S the app asks
the watcher which stations went silent.

The e-stop (`watcher.estop`) blocks up to two seconds: it runs on a thread of
its own, which posts the stations' answers back; each is a notification and a
line of the log at the bottom. The e-stop keys start that thread from Textual's
input thread (app/estop_key.py), so a busy UI loop never delays the query; the
key's action on the loop then only logs it. The station the per-station key
stops is `chosen_station`, a plain attribute the loop keeps to the focused tile.
"""

from __future__ import annotations

import threading
import time

from textual import on
from textual.app import App, ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.driver import Driver
from textual.message import Message
from textual.widgets import Footer, Header, Log, Static

from app import keymap
from app.classroom.tile import StationTileView
from app.estop_key import EstopTap, tap_estop_key
from app.network.classroom import ClassroomWatcher, EstopReply, StationTile
from app.safe_text import shown
from app.screens.help import HelpScreen
from rhino.text import visible, visible_name

REDRAW_PERIOD_S = 0.1  # at most ten redraws a second, however many stations talk (the heartbeat is 8 Hz)
CHECK_LOST_PERIOD_S = 0.25
NO_SECRET_TEXT = ("⚠ no e-stop secret: the stations will refuse this classroom's e-stops "
                  "(--zenoh-config: docs/lab-room/classroom.json5)")


def title_text(tiles: tuple[StationTile, ...]) -> str:
    """The header's title.

    >>> title_text(())
    'classroom: 0 stations, 0 lost'
    """
    lost = sum(tile.lost for tile in tiles)
    return f"classroom: {len(tiles)} station{'' if len(tiles) == 1 else 's'}, {lost} lost"


def reply_text(reply: EstopReply) -> str:
    """A station's answer to an e-stop, as the log shows it (the station's words made visible).

    >>> reply_text(EstopReply("b1", False, "refused\x1b]2;PWNED\x07"))
    'b1: refused␛]2;PWNED␇'
    >>> reply_text(EstopReply("bench3", True, "stopped bench3"))
    'bench3 stopped'
    >>> reply_text(EstopReply("bench4", False, "refused: no proof of the lab's secret"))
    "bench4: refused: no proof of the lab's secret"
    """
    station = visible_name(reply.station)
    return f"{station} stopped" if reply.accepted else f"{station}: {visible(reply.text)}"


class StationsChanged(Message):
    """The watcher saw a change (posted from its thread, at most one in flight)."""


class EstopAnswered(Message):
    def __init__(self, station: str | None, replies: tuple[EstopReply, ...]) -> None:
        super().__init__()
        self.station = station
        self.replies = replies


class ClassroomApp(App[str | None]):
    CSS_PATH = "classroom.tcss"
    TITLE = "classroom"
    HORIZONTAL_BREAKPOINTS = [(0, "-narrow"), (100, "-normal"), (160, "-wide")]
    BINDINGS = [
        Binding(keymap.ESTOP_KEY, "estop", "E-STOP station", priority=True),
        Binding(keymap.ESTOP_ALL_KEY, "estop_all", "E-STOP all", priority=True),
        Binding(keymap.CLASSROOM_OPEN_KEY, "open", "Open station"),
        Binding("question_mark", "help", "Help", priority=True),
        Binding("ctrl+q", "quit", "Quit", priority=True),
    ]

    def __init__(self, watcher: ClassroomWatcher, selected: str | None = None) -> None:
        super().__init__()
        self.watcher = watcher
        self.selected = selected  # the station to choose at start (the one just opened)
        self.views: dict[str, StationTileView] = {}
        self.redraws = 0
        self._change_posted = False  # a StationsChanged is in flight (set on the watcher's thread)
        self._listening = False
        self._focus_chosen = False
        self._last_redraw_s = 0.0
        self._redraw_timer = None
        self._grid: VerticalScroll | None = None
        self.stamp = lambda: time.strftime("%H:%M:%S")  # the log's times (a test pins them)
        # The focused tile's station, for the input thread's e-stop (it never reads widgets).
        self.chosen_station: str | None = None
        self.estop_taps = {keymap.ESTOP_KEY: EstopTap(self._estop_chosen_now, keymap.ESTOP_KEY),
                           keymap.ESTOP_ALL_KEY: EstopTap(self._estop_all_now, keymap.ESTOP_ALL_KEY)}

    def _build_driver(self, headless: bool, inline: bool, mouse: bool, size: tuple[int, int] | None) -> Driver:
        """Textual's driver, with the e-stop keys taken on its input thread."""
        driver = super()._build_driver(headless, inline, mouse, size)
        for tap in self.estop_taps.values():
            tap_estop_key(driver, tap)
        return driver

    def _estop_chosen_now(self) -> bool:
        """On the input thread: the chosen station's e-stop query, started now (False: none chosen)."""
        station = self.chosen_station
        if station is None:
            return False  # the loop's action says how to choose one
        self._start_estop(station)
        return True

    def _estop_all_now(self) -> bool:
        self._start_estop(None)
        return True

    def compose(self) -> ComposeResult:
        yield Header()
        yield Static(NO_SECRET_TEXT, id="no-secret")
        yield VerticalScroll(id="tiles")
        yield Static("no station seen yet: waiting for the stations' heartbeats", id="no-stations")
        yield Log(id="estop-log", max_lines=500)
        yield Footer()

    def on_mount(self) -> None:
        endpoint = self.watcher.options.endpoint
        self.sub_title = endpoint or ""
        self.query_one("#no-secret").display = not self.watcher.secret_configured
        log = self.query_one("#estop-log", Log)
        log.border_title = "e-stops and the stations' answers"
        log.border_subtitle = f"an e-stop clears only at the station itself ({keymap.ESTOP_CLEAR_KEY} there)"
        # Found once: a query walks the whole screen, and redraws come ten a second.
        self._grid = self.query_one("#tiles", VerticalScroll)
        self._no_stations = self.query_one("#no-stations", Static)
        self._listening = True
        self.watcher.add_listener(self._watcher_changed)
        self.set_interval(CHECK_LOST_PERIOD_S, self._check_lost)
        self._redraw()

    def on_unmount(self) -> None:
        self._grid = None
        self._listening = False  # the watcher outlives the app: its listener goes
        self.watcher.remove_listener(self._watcher_changed)

    # ------------------------------------------------------------------ refresh
    def _watcher_changed(self) -> None:
        """On the watcher's thread: only a message, and none while one is in flight."""
        if not self._listening or self._change_posted:
            return
        self._change_posted = True
        self.post_message(StationsChanged())

    @on(StationsChanged)
    def _stations_changed(self) -> None:
        wait_s = self._last_redraw_s + REDRAW_PERIOD_S - time.monotonic()
        if wait_s <= 0:
            self._redraw()
        elif self._redraw_timer is None:
            self._redraw_timer = self.set_timer(wait_s, self._redraw)

    def _redraw(self) -> None:
        if self._redraw_timer is not None:
            self._redraw_timer.stop()
            self._redraw_timer = None
        # Cleared before reading the tiles: a change after this read posts again.
        self._change_posted = False
        self._last_redraw_s = time.monotonic()
        self.redraws += 1
        grid = self._grid
        if grid is None or not grid.is_attached:  # closing: the screen is gone, nothing to draw on
            return
        tiles = self.watcher.tiles()
        now_ns = self.watcher.clock_ns()
        for tile in tiles:
            view = self.views.get(tile.name)
            if view is None:
                view = self._add_view(grid, tile.name)
            view.show(tile, now_ns)
        self._no_stations.display = not tiles
        title = title_text(tiles)
        if title != self.title:
            self.title = title

    def _add_view(self, grid: VerticalScroll, name: str) -> StationTileView:
        view = StationTileView(name)
        later = sorted(other for other in self.views if other > name)
        self.views[name] = view
        if later:
            grid.mount(view, before=self.views[later[0]])
        else:
            grid.mount(view)
        if not self._focus_chosen and self.selected in (None, name):
            self._focus_chosen = True  # the first tile, or the station chosen last time
            self.call_after_refresh(view.focus)
        return view

    def _check_lost(self) -> None:
        self.watcher.check_lost()  # its listener posts the change, if any
        now_ns = self.watcher.clock_ns()
        for view in self.views.values():
            view.show_silence(now_ns)

    # ------------------------------------------------------------------ choosing
    def _ordered_views(self) -> list[StationTileView]:
        return [self.views[name] for name in sorted(self.views)]

    def selected_view(self) -> StationTileView | None:
        focused = self.focused
        return focused if isinstance(focused, StationTileView) else None

    def action_move(self, dx: int, dy: int) -> None:
        views = self._ordered_views()
        if not views:
            return
        current = self.selected_view()
        if current is None:
            views[0].focus()
            return
        columns = max(1, self.query_one("#tiles").styles.grid_size_columns or 1)
        index = views.index(current) + dx + dy * columns
        if 0 <= index < len(views):
            views[index].focus()

    def action_open(self) -> None:
        view = self.selected_view()
        if view is not None:
            self.exit(view.station)

    @on(StationTileView.Chosen)
    def _tile_clicked(self, message: StationTileView.Chosen) -> None:
        self.exit(message.station)

    def action_help(self) -> None:
        self.push_screen(HelpScreen(keymap.CLASSROOM_MARKDOWN))

    # ------------------------------------------------------------------ e-stop
    def on_descendant_focus(self, event) -> None:
        widget = event.widget
        self.chosen_station = widget.station if isinstance(widget, StationTileView) else None

    def on_descendant_blur(self, event) -> None:
        if isinstance(event.widget, StationTileView) and self.chosen_station == event.widget.station:
            self.chosen_station = None

    def action_estop(self) -> None:
        if self.estop_taps[keymap.ESTOP_KEY].take_sent():
            self.log_line(f"E-STOP sent to {visible_name(self.chosen_station or 'the chosen station')} ...")
            return
        view = self.selected_view()
        if view is None:
            self.notify(f"no station chosen: choose one with the arrows ({keymap.ESTOP_ALL_KEY} stops every station)",
                        severity="warning")
            return
        self._send_estop(view.station)

    def action_estop_all(self) -> None:
        if self.estop_taps[keymap.ESTOP_ALL_KEY].take_sent():
            self.log_line("E-STOP sent to every station ...")
            return
        self._send_estop(None)

    def _send_estop(self, station: str | None) -> None:
        self.log_line(f"E-STOP sent to {visible_name(station or 'every station')} ...")
        self._start_estop(station)

    def _start_estop(self, station: str | None) -> None:
        """The query on a thread of its own (from the loop or from the input thread)."""
        threading.Thread(target=self._estop_worker, args=(station,), name="classroom-estop", daemon=True).start()

    def _estop_worker(self, station: str | None) -> None:
        """On its own thread: the watcher's query blocks up to two seconds."""
        try:
            replies = self.watcher.estop(station)
        except Exception as exc:  # the network failed under us: say so, do not crash the room's view
            replies = (EstopReply(station or "all", False, f"e-stop not sent: {visible(exc)}"),)
        self.post_message(EstopAnswered(station, replies))

    @on(EstopAnswered)
    def _estop_answered(self, message: EstopAnswered) -> None:
        for reply in message.replies:
            text = reply_text(reply)
            self.log_line(text)
            self.notify(shown(text), title="E-STOP", severity="information" if reply.accepted else "error")

    def log_line(self, text: str) -> None:
        self.query_one("#estop-log", Log).write_line(f"{self.stamp()}  {text}")

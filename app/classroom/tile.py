"""One station's tile in the classroom: its name, robot, state, e-stop, error, recording, angles, camera.

A tile is a column of one-datum fields (`TileField`, a line or two of text
each) and the camera thumbnail (the Vision pane's `ImageView`). `show(tile)`
takes the watcher's newest `StationTile` and redraws only the fields whose
text changed: a field's redraw is a plain `refresh()` of its own cells (no
layout pass, no recompose), so thirty tiles at five heartbeats a second cost
little. `renders` counts the `show` calls that changed something (the
benchmark's per-tile update rate).

A lost station keeps its last data, dimmed, with a red border and
"LOST · silent 0:04" on it (`show_silence` keeps the seconds current); a
heartbeat again brings it back.
"""

from __future__ import annotations

from rich.text import Text
from textual import events
from textual.app import ComposeResult
from textual.binding import Binding
from textual.message import Message
from textual.widget import Widget

from app.network.classroom import StationTile
from app.safe_text import shown_name
from app.widgets.image_view import ImageView
from rhino.numbers import duration_text
from rhino.text import NAME_MAX_CHARS, visible

ESTOP_MARK = "■ E-STOP"


def lost_text(silent_s: float) -> str:
    """The lost tile's mark.

    >>> lost_text(4.4), lost_text(75.0)
    ('LOST · silent 0:04', 'LOST · silent 1:15')
    """
    return f"LOST · silent {duration_text(silent_s)}"


def estop_text(estopped: bool, estop_by: str) -> str:
    """The e-stop field: loud when on (and who stopped it, when it came over the network).

    >>> estop_text(True, "classroom ta-laptop"), estop_text(True, ""), estop_text(False, "")
    ('■ E-STOP by classroom ta-laptop', '■ E-STOP', 'motors enabled')
    """
    if not estopped:
        return "motors enabled"
    return f"{ESTOP_MARK} by {estop_by}" if estop_by else ESTOP_MARK


def field_texts(tile: StationTile) -> dict[str, str]:
    """The text of each field of a tile, by field id (before its first heartbeat: waiting).

    Every text came from the station: its control characters are shown, never obeyed
    (a state of "moving\\x1b[2J" would wipe the screen), and it is cut to a length.

    >>> from rhino.topics.station_status import StationStatus
    >>> s = StationStatus("b1", "sim", "moving\x1b[2J", False, "", "", (), ())
    >>> field_texts(StationTile("b1", s, None, 0, False, 1))["state"]
    'moving␛[2J'
    """
    status = tile.status
    if status is None:
        return {"robot": "waiting for its first status", "state": "", "estop": "", "error": "",
                "recording": "", "angles": ""}
    return {
        "robot": f"robot: {visible(status.robot, NAME_MAX_CHARS)}",
        "state": visible(status.state, NAME_MAX_CHARS),
        "estop": estop_text(status.estopped, visible(status.estop_by, NAME_MAX_CHARS)),
        "error": f"error: {visible(status.last_error, 200)}" if status.last_error else "no error",
        "recording": f"rec: {visible(status.recording, NAME_MAX_CHARS)}" if status.recording else "not recording",
        "angles": visible(status.angles_text()),
    }


def wrap_pairs(angles_text: str, width: int) -> str:
    """`angles_text` ("θ1 10.0  θ2 -20.5  ...") in lines of at most `width`, broken between joints.

    >>> print(wrap_pairs("θ1 10.0  θ2 -20.5  θ3 30.0", 18))
    θ1 10.0  θ2 -20.5
    θ3 30.0
    """
    lines: list[str] = []
    for pair in angles_text.split("  "):
        if lines and len(lines[-1]) + 2 + len(pair) <= width:
            lines[-1] += "  " + pair
        else:
            lines.append(pair)
    return "\n".join(lines)


class TileField(Widget):
    """One datum of a tile: a line (or two) of text, redrawn without a layout pass.

    The e-stop and the error wrap to a second line when long (their height follows
    the text: a layout pass, but they change seldom); the angles always have two.
    """

    WRAPPED = ("estop", "error")

    def __init__(self, field: str) -> None:
        super().__init__(classes=f"tile-field tile-{field}")
        self.field = field
        self.text = ""

    def show(self, text: str) -> bool:
        if text == self.text:
            return False
        self.text = text
        self.refresh(layout=self.field in self.WRAPPED)
        return True

    def render(self) -> Text:
        if self.field == "angles":  # broken between joints, never inside one's "θ3 30.0"
            return Text(wrap_pairs(self.text, self.size.width))
        return Text(self.text, no_wrap=self.field not in self.WRAPPED, overflow="ellipsis")


class StationTileView(Widget, can_focus=True):
    """A station's tile; focus is the selection (Enter or a click opens the station)."""

    class Chosen(Message):
        """The user chose this station (a click on its tile)."""

        def __init__(self, station: str) -> None:
            super().__init__()
            self.station = station

    # Here, not on the app: the scrolling grid around the tiles binds the arrows to scrolling.
    BINDINGS = [
        Binding("up", "app.move(0, -1)", "Up", show=False),
        Binding("down", "app.move(0, 1)", "Down", show=False),
        Binding("left", "app.move(-1, 0)", "Left", show=False),
        Binding("right", "app.move(1, 0)", "Right", show=False),
    ]

    FIELDS = ("robot", "state", "estop", "error", "recording", "angles")

    def __init__(self, name: str) -> None:
        super().__init__(classes="station-tile")
        self.station = name
        self.border_title = shown_name(name)  # a border title is markup
        self.renders = 0  # the show() calls that changed the tile (the benchmark reads it)
        self.tile: StationTile | None = None  # the newest given
        self._drawn: StationTile | None = None  # the one on screen
        self._ready = False
        self._silent_text = ""

    def compose(self) -> ComposeResult:
        for field in self.FIELDS:
            yield TileField(field)
        yield ImageView(f"thumbnail-{self.station}", "", classes="tile-thumbnail")

    def on_mount(self) -> None:
        self._image = self.query_one(ImageView)
        self._image.placeholder = "no camera"
        self._fields = list(self.query(TileField))  # found once: a draw is ~8 a second a tile
        self._ready = True  # (Textual's is_mounted turns True only after on_mount)
        if self.tile is not None:  # given before it was mounted: draw it now
            self._draw(self.tile, None)

    def show(self, tile: StationTile, now_ns: int | None = None) -> bool:
        """Draw `tile` (the fields that changed; later, once mounted); whether anything did."""
        self.tile = tile
        if not self._ready or tile is self._drawn:
            return False
        return self._draw(tile, now_ns)

    def _draw(self, tile: StationTile, now_ns: int | None) -> bool:
        old, self._drawn = self._drawn, tile
        texts = field_texts(tile)
        for field in self._fields:
            field.show(texts[field.field])
        if old is None or old.thumbnail_bgr is not tile.thumbnail_bgr:
            self._image.set_image(tile.thumbnail_bgr)
        status = tile.status
        self.set_class(status is not None and status.estopped, "-estopped")
        self.set_class(bool(status and status.last_error), "-error")
        self.set_class(tile.lost, "-lost")
        if not tile.lost and self._silent_text:
            self._silent_text = ""
            self.border_subtitle = ""
        elif now_ns is not None:
            self.show_silence(now_ns)
        self.renders += 1
        return True

    def show_silence(self, now_ns: int) -> None:
        """A lost tile's "silent m:ss", as the seconds go by (the watcher's clock)."""
        if self.tile is None or not self.tile.lost:
            return
        text = lost_text(max(0.0, (now_ns - self.tile.last_seen_ns) / 1e9))
        if text != self._silent_text:
            self._silent_text = text
            self.border_subtitle = text

    def on_click(self, event: events.Click) -> None:
        self.post_message(self.Chosen(self.station))

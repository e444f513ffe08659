"""The Vision pane (labs 5 and 6): the lab's four windows, the histogram, the objects.

The camera thread (app/camera.py) does the work; results come down through
`show_result()` on the UI thread, and the pane's controls go back up as
`VisionControl` messages for the app to pass to the camera. Changing the
noise threshold redraws the shown frame at once (`with_min_area`, no
relabeling), and later frames use it too.
"""

from __future__ import annotations

from dataclasses import dataclass

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Grid, Horizontal, Vertical, VerticalScroll
from textual.message import Message
from textual.widgets import ContentSwitcher, DataTable, Input, Label, Static

from app import keymap
from app.panes.base import Pane
from app.widgets.image_view import ImageView
from app.widgets.vision_text import crop_around, histogram_text, walkthrough_text
from rhino.errors import RhinoError
from vision.pipeline import RoiRC, VisionResult

VIEWS = (("color", "colour"), ("gray", "grayscale"), ("thresholded", "thresholded"),
         ("objects", "associated objects"))
# The walk-through crop: two scans of 18 columns side by side fit the 80 columns
# left of the side panel in a 120-column terminal.
CROP_ROWS, CROP_COLS = 16, 18
MIN_AREA_STEP = 1.5
# The largest objects only: with the noise threshold at 1 px every pegboard hole
# is an object, and a table of hundreds of rows redrawn at 10 Hz starves the UI.
MAX_TABLE_ROWS = 30  # + and - multiply / divide the noise threshold by this


@dataclass
class VisionControl(Message):
    """Ask the camera for new pipeline parameters (min_area_px, roi_rc, color_mode)."""

    changes: dict


def parse_min_area(text: str) -> int | None:
    """The noise threshold typed in the field: a pixel count >= 1, or "auto" (None).

    >>> parse_min_area(" 250 "), parse_min_area("auto"), parse_min_area("")
    (250, None, None)
    >>> parse_min_area("-3")
    Traceback (most recent call last):
    ...
    ValueError: noise threshold: '-3' is not a pixel count >= 1 (or auto)
    """
    text = text.strip().lower()
    if text in ("", "auto", "a"):
        return None
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise ValueError(f"noise threshold: '{text}' is not a pixel count >= 1 (or auto)")
    return value


def stepped_min_area(current: int, up: bool) -> int:
    """The next noise threshold for + (up) or - (down): a factor of 1.5, at least 1 px apart.

    >>> stepped_min_area(100, True), stepped_min_area(100, False), stepped_min_area(1, False)
    (150, 66, 1)
    """
    value = int(current * MIN_AREA_STEP) if up else int(current / MIN_AREA_STEP)
    if up:
        value = max(value, current + 1)
    return max(1, value)


def _swatch(bgr: tuple[int, int, int]) -> str:
    return f"[rgb({bgr[2]},{bgr[1]},{bgr[0]})]██[/]"


class VisionPane(Horizontal, Pane):
    """Four views, the histogram, the object table and the controls; see the module docstring."""

    BINDINGS = [
        Binding(keymap.VISION_MORE_KEY, "min_area(1)", "Noise +"),
        Binding(keymap.VISION_LESS_KEY, "min_area(-1)", "Noise -"),
        Binding(keymap.VISION_AUTO_KEY, "min_area(0)", "Auto noise"),
        Binding(keymap.VISION_ROI_KEY, "toggle_roi", "ROI"),
        Binding(keymap.VISION_COLOR_KEY, "toggle_color", "Colour mode"),
        Binding(keymap.VISION_WALK_KEY, "toggle_walkthrough", "Walk-through"),
        Binding(keymap.VISION_FINE_KEY, "toggle_fine", "Finer"),
    ]

    can_focus = True

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.result: VisionResult | None = None
        self.shown_count = 0
        self.source = "camera"
        self.board_roi: RoiRC | None = None
        self.roi_on = False
        self.color_mode = False
        self.crop_center_rc: tuple[float, float] | None = None
        self.last_click: str = ""
        self.stats_line = ""
        # The noise threshold chosen here (None: automatic), once one is: a frame the
        # camera processed before it had the new value is shown with it all the same.
        self.min_area_chosen = False
        self.min_area_px: int | None = None

    def compose(self) -> ComposeResult:
        with Vertical(id="vision-left"):
            with ContentSwitcher(initial="vision-views", id="vision-switcher"):
                with Grid(id="vision-views"):
                    for view, title in VIEWS:
                        yield ImageView(view, title, id=f"view-{view}", classes="image-view")
                yield VerticalScroll(Static("", id="vision-walk-text"), id="vision-walk")
        with Vertical(id="vision-right"):
            yield Static("camera: starting...", id="vision-status")
            yield Static("", id="vision-problem", classes="error")
            yield Static("", id="vision-histogram")
            with Horizontal(id="vision-min-area-row"):
                yield Label("noise px", id="vision-min-area-label")
                yield Input(placeholder="auto", id="vision-min-area")
            yield Static("click a view: (row, col) and the object there", id="vision-click")
            yield DataTable(id="vision-objects", cursor_type="none", zebra_stripes=True)
            yield Static("", id="vision-stats")

    def on_mount(self) -> None:
        table = self.query_one("#vision-objects", DataTable)
        table.can_focus = False
        table.add_columns("id", "colour", "pixels", "row", "col")

    # -------------------------------------------------- attributes down
    def set_source(self, description: str, board_roi: RoiRC | None, roi_on: bool,
                   color_mode: bool) -> None:
        self.source = description
        self.board_roi = board_roi
        self.roi_on = roi_on
        self.color_mode = color_mode
        self._update_status()

    def show_problem(self, text: str) -> None:
        self.query_one("#vision-problem", Static).update(text)
        for view in self.query(ImageView):
            if view.image is None:
                view.placeholder = "no image: see the message on the right"
                view.refresh()

    def show_stats(self, line: str) -> None:
        self.stats_line = line
        self.query_one("#vision-stats", Static).update(line)

    def show_result(self, result: VisionResult) -> None:
        """A new frame's result (or the same frame with a new noise threshold)."""
        if self.min_area_chosen and result.params.min_area_px != self.min_area_px:
            result = result.with_min_area(self.min_area_px)  # no flicker back to the old count
        self.result = result
        self.shown_count += 1
        if self.query_one("#vision-switcher", ContentSwitcher).current == "vision-views":
            self._show_views(result)
        self._update_status()
        self.query_one("#vision-histogram", Static).update(
            histogram_text(result.histogram, result.threshold, 36, 5)
        )
        field = self.query_one("#vision-min-area", Input)
        if not field.has_focus:
            field.value = "auto" if result.min_area_auto else str(result.min_area_px)
        self._update_table(result)
        if self.query_one("#vision-switcher", ContentSwitcher).current == "vision-walk":
            self._update_walkthrough()

    def _show_views(self, result: VisionResult) -> None:
        """The four images; a view is drawn (by the pipeline) only when it is shown."""
        views = result.views()
        for view, _ in VIEWS:
            self.query_one(f"#view-{view}", ImageView).set_image(views[view])

    def _update_status(self) -> None:
        r = self.result
        roi = "off"
        if self.roi_on and r is not None:
            roi = f"rows {r.roi_rc[0]}-{r.roi_rc[2]}, cols {r.roi_rc[1]}-{r.roi_rc[3]}"
        elif self.roi_on:
            roi = "on"
        lines = [f"[b]{self.source}[/]"]
        if r is not None:
            rows, cols = r.gray.shape
            t = "none" if r.threshold is None else f"z <= {r.threshold}"
            auto = " auto" if r.min_area_auto else ""
            lines.append(f"{cols}x{rows} px, threshold {t}")
            lines.append(f"[b reverse] objects {r.object_count} [/]")
            lines.append(f"noise: {r.noise_count} under {r.min_area_px} px{auto}")
        lines.append(f"ROI {roi}")
        lines.append(f"colour mode {'on' if self.color_mode else 'off'}")
        self.query_one("#vision-status", Static).update("\n".join(lines))

    def _update_table(self, result: VisionResult) -> None:
        table = self.query_one("#vision-objects", DataTable)
        table.clear()
        for obj in result.objects[:MAX_TABLE_ROWS]:
            r, c = obj.centroid_rc
            table.add_row(str(obj.id), _swatch(obj.color_bgr), str(obj.area_px),
                          f"{r:.1f}", f"{c:.1f}")
        hidden = result.object_count - MAX_TABLE_ROWS
        if hidden > 0:
            table.add_row("", "", f"+{hidden} more", "", "")

    def _update_walkthrough(self) -> None:
        out = self.query_one("#vision-walk-text", Static)
        r = self.result
        if r is None:
            out.update("no frame yet")
            return
        if self.crop_center_rc is not None:
            crop = crop_around(self.crop_center_rc, r.gray.shape, CROP_ROWS, CROP_COLS)
        elif r.objects:
            # Through the peg hole of the largest object: two arms join below it,
            # the equivalence case of the lab's first scan.
            crop = crop_around(r.objects[0].centroid_rc, r.gray.shape, CROP_ROWS, CROP_COLS, above=4)
        else:
            crop = crop_around((r.gray.shape[0] / 2, r.gray.shape[1] / 2), r.gray.shape,
                               CROP_ROWS, CROP_COLS)
        try:
            text = walkthrough_text(r.walkthrough(crop))
        except RhinoError as exc:
            out.update(str(exc))
            return
        text.append("\nclick a view to choose the crop (it is centred on the click); "
                    f"{keymap.VISION_WALK_KEY} returns to the views", "dim")
        out.update(text)

    # -------------------------------------------------- clicks and keys
    @on(ImageView.Clicked)
    def _clicked(self, message: ImageView.Clicked) -> None:
        message.stop()
        self.focus()  # the pane's keys work after a click
        r = self.result
        if r is None:
            return
        row, col = message.row, message.col
        self.crop_center_rc = (row, col)
        for view in self.query(ImageView):
            view.set_marker((row, col))
        obj = r.object_at(row, col)
        title = dict(VIEWS)[message.view]
        what = (f"object {obj.id} {_swatch(obj.color_bgr)} {obj.area_px} px, centroid "
                f"({obj.centroid_rc[0]:.1f}, {obj.centroid_rc[1]:.1f})" if obj is not None
                else "background" if not r.mask[row, col] else "noise (under the threshold)")
        self.last_click = f"{title} (row {row}, col {col}): {what}"
        self.query_one("#vision-click", Static).update(self.last_click)

    def action_min_area(self, direction: int) -> None:
        r = self.result
        if direction == 0:
            value = None
        elif r is None:
            return
        else:
            value = stepped_min_area(r.min_area_px, direction > 0)
        self.apply_min_area(value)

    def apply_min_area(self, value: int | None) -> None:
        self.min_area_chosen, self.min_area_px = True, value
        self.post_message(VisionControl({"min_area_px": value}))
        if self.result is not None:
            self.show_result(self.result.with_min_area(value))

    @on(Input.Submitted, "#vision-min-area")
    def _typed_min_area(self, event: Input.Submitted) -> None:
        problem = self.query_one("#vision-problem", Static)
        try:
            value = parse_min_area(event.value)
        except ValueError as exc:
            problem.update(str(exc))
            return
        problem.update("")
        self.apply_min_area(value)
        self.focus()

    def action_toggle_roi(self) -> None:
        self.roi_on = not self.roi_on
        self.post_message(VisionControl({"roi_rc": self.roi_rc}))
        self._update_status()

    @property
    def roi_rc(self) -> RoiRC | None:
        if not self.roi_on:
            return None
        if self.board_roi is not None:
            return self.board_roi
        if self.result is None:
            return None
        # No known board: leave out a margin of 1/16 of the frame on each side.
        rows, cols = self.result.gray.shape
        return (rows // 16, cols // 16, rows - 1 - rows // 16, cols - 1 - cols // 16)

    def action_toggle_color(self) -> None:
        self.color_mode = not self.color_mode
        self.post_message(VisionControl({"color_mode": self.color_mode}))
        self._update_status()

    def action_toggle_fine(self) -> None:
        """Braille dots (four times the detail) or half blocks, for all four views."""
        views = list(self.query(ImageView))
        fine = not views[0].fine if views else False
        for view in views:
            view.set_fine(fine)

    def action_toggle_walkthrough(self) -> None:
        switcher = self.query_one("#vision-switcher", ContentSwitcher)
        if switcher.current == "vision-walk":
            switcher.current = "vision-views"
            if self.result is not None:
                self._show_views(self.result)
        else:
            switcher.current = "vision-walk"
            self._update_walkthrough()

"""The Vision pane (labs 5 and 6): the lab's four windows, the histogram, the objects.

The camera thread (app/lab/camera.py) does the work; results come down through
`show_result()` on the UI thread, and the pane's controls go back up as
`VisionControl` messages for the app to pass to the camera. Changing the
noise threshold redraws the shown frame at once (`with_min_area`, no
relabeling), and later frames use it too.

Lab 6 (`app/panes/vision_pick.py`): with a calibration (`show_calibration`)
the object table has each centroid's world (x_w, y_w) and a click reports it;
a left click on a block asks to pick it, a right click on a free spot to place
it (`PickPlaceAsk`); the keyboard does the same with the object table, a
cursor over the views (arrows) and enter. Runs come back down through
`show_pick_place`.
"""

from __future__ import annotations

from textual import events, on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Grid, Horizontal, Vertical, VerticalScroll
from textual.widgets import ContentSwitcher, DataTable, Input, Label, Static

from app import keymap
from app.panes.base import Pane
from app.panes.vision_filters import VisionControl, VisionFilters
from app.panes.vision_modes import (
    THRESHOLD_NAMES,
    dropped_at,
    dropped_counts_text,
    dropped_rows,
    dropped_text,
    filter_drops,
    needs_layout,
)
from app.panes.vision_noise import noise_line, parse_min_area, stepped_min_area
from app.panes.vision_pick import (
    NOT_MAPPED,
    PICK_STATE_KEY,
    VisionPicking,
    calibration_text,
    size_mismatch,
    wizard_hint,
    world_text,
)
from app.panes.vision_replay import VisionReplay, object_cells
from app.panes.vision_replay import swatch as _swatch
from app.panes.vision_walk import moved_crop
from app.panes.vision_walkthrough import VisionWalkthrough
from app.safe_text import recorded_line, shown
from app.widgets import pixel_view
from app.widgets.field import Field
from app.widgets.image_view import LEFT_BUTTON, RIGHT_BUTTON, ImageView
from app.widgets.vision_text import histogram_text
from rhino.config.robot import GripperConfig
from rhino.tasks.pick_checks import holding_now
from rhino.topics.messages import PaneState
from vision.pipeline import RoiRC, VisionResult

VIEWS = (("color", "colour"), ("gray", "grayscale"), ("thresholded", "thresholded"),
         ("objects", "associated objects"))
# The walk-through crop is sized to the room it has (app/panes/vision_walk.py).
# The largest objects only: with the noise threshold at 1 px every pegboard hole
# is an object, and a table of hundreds of rows redrawn at 10 Hz starves the UI.
MAX_TABLE_ROWS = 30
HISTOGRAM_WIDTH = 36  # columns, where the side column has them
HISTOGRAM_ROWS = 6  # the bars and the axis line (#vision-histogram's height)


class VisionPane(Horizontal, Pane, VisionFilters, VisionWalkthrough, VisionReplay, VisionPicking):
    """Four views, the histogram, the object table and the controls; see the module docstring."""

    # Finer, Any/blocks and Learn background are off the footer (the status line names o and B;
    # help and the palette have all): at 200 columns the footer then shows E-STOP and Help too.
    BINDINGS = [
        Binding(keymap.VISION_MORE_KEY, "min_area(1)", "Noise +"),
        Binding(keymap.VISION_LESS_KEY, "min_area(-1)", "Noise -"),
        Binding(keymap.VISION_AUTO_KEY, "min_area(0)", "Auto noise"),
        Binding(keymap.VISION_ROI_KEY, "toggle_roi", "ROI"),
        Binding(keymap.VISION_COLOR_KEY, "toggle_color", "Colour mode"),
        Binding(keymap.VISION_WALK_KEY, "toggle_walkthrough", "Walk-through"),
        Binding(keymap.VISION_FINE_KEY, "toggle_fine", "Finer", show=False),
        Binding(keymap.VISION_PIXELS_KEY, "toggle_pixels", "True pixels / text views", show=False),
        Binding(keymap.VISION_UNDISTORT_KEY, "toggle_undistort", "Undistort"),
        Binding(keymap.VISION_THRESHOLD_KEY, "cycle_threshold", "Threshold mode"),
        Binding(keymap.VISION_OBJECTS_KEY, "toggle_objects", "Any/blocks", show=False),
        Binding(keymap.VISION_LEARN_BACKGROUND_KEY, "learn_background", "Learn background", show=False),
        Binding(keymap.VISION_ENTER_KEY, "enter", "Pick/place"),
        *(Binding(key, f"cursor({dr}, {dc})", "Cursor", show=key == "up", key_display="arrows")
          for key, (dr, dc) in keymap.VISION_CURSOR_KEYS.items()),
        *(Binding(f"shift+{key}", f"cursor({dr * keymap.VISION_CURSOR_BIG_STEP}, "
                  f"{dc * keymap.VISION_CURSOR_BIG_STEP})", "Cursor x5", show=False)
          for key, (dr, dc) in keymap.VISION_CURSOR_KEYS.items()),
        Binding(keymap.VISION_PAUSE_KEY, "pick_control('pause')", "Pause", show=False),
        Binding(keymap.VISION_STOP_KEY, "pick_control('stop')", "Stop", show=False),
    ]

    can_focus = True

    def __init__(self, gripper: GripperConfig, **kwargs) -> None:
        super().__init__(**kwargs)
        self.gripper = gripper  # what "holding a block" is read from (`holding_now`)
        self.result: VisionResult | None = None
        self.shown_count = 0
        self.source = "camera"
        self.board_roi: RoiRC | None = None
        self.roi_on = False
        self.color_mode = False
        self.crop_center_rc: tuple[float, float] | None = None
        self.walk_crop: tuple[int, int, int, int] | None = None  # the walk-through's (r0, c0, r1, c1)
        self.last_click: str = ""
        self.stats_line = ""
        self.status_text = ""
        # The noise threshold chosen here (None: automatic), once one is: a frame the
        # camera processed before it had the new value is shown with it all the same.
        self.min_area_chosen = False
        self.min_area_px: int | None = None
        # Lab 6: the calibration in use (vision.calibration.file.Calibration), or why none.
        self.calibration = None
        self.calibration_problem = ""
        self.undistort_on = False
        self.cursor_rc: tuple[int, int] | None = None  # the keyboard cursor over the views
        self.pick_progress = None  # the pick-and-place run's RunProgress, once one ran
        self.holding = False  # the gripper holds a block (a place is offered, not a pick)
        self.pick_line = ""
        self.noise_problem = ""  # the noise field's error, while the problem line shows it
        self.camera_problem = ""  # the camera's (show_problem), shown again once that error goes
        self._init_filters()
        self.recorded = None  # in a replay: the shown frame's recorded /vision/objects (VisionReplay)

    def show_snapshot(self, snapshot) -> None:
        """The gripper's hold, as the snapshot tells it (the simulator's world, else its counts)."""
        self.follow_holding(holding_now(self.gripper, snapshot.status.counts, snapshot.truth))

    def compose(self) -> ComposeResult:
        with Vertical(id="vision-left"):
            with ContentSwitcher(initial="vision-views", id="vision-switcher"):
                with Grid(id="vision-views"):
                    for view, title in VIEWS:
                        yield ImageView(view, title, id=f"view-{view}", classes="image-view")
                yield VerticalScroll(Static("", id="vision-walk-text"), id="vision-walk")
        with Vertical(id="vision-right"):
            # The texts scroll above the objects table, which keeps its rows on screen: long
            # texts (no calibration, a refusal) pushed it off at 120x40, and at 80x24 it was a
            # scroll away.
            with VerticalScroll(id="vision-info", can_focus=False):  # tab: the noise field, the table
                yield Static("camera: starting...", id="vision-status")
                yield Static("", id="vision-problem", classes="error")
                yield Static("", id="vision-histogram")
                with Horizontal(id="vision-min-area-row"):
                    yield Label("noise px", id="vision-min-area-label")
                    yield Field(placeholder="auto", id="vision-min-area")
                yield Static(self.background_line, id="vision-background")
                yield Static("", id="vision-calibration")
                yield Static("click a view: (row, col) and the object there", id="vision-click")
                yield Static("", id="vision-pick")
                yield Static("", id="vision-stats")
            yield DataTable(id="vision-objects", cursor_type="row", zebra_stripes=True, cell_padding=0)

    def on_mount(self) -> None:
        table = self.query_one("#vision-objects", DataTable)
        # Right-aligned columns, a space before each (no cell padding: the panel is narrow).
        table.add_columns(" id", "   ", "    px", "   row", "   col", " x_w cm", " y_w cm")
        self._show_calibration_text()

    # -------------------------------------------------- attributes down
    def set_source(self, description: str, board_roi: RoiRC | None, roi_on: bool,
                   color_mode: bool) -> None:
        self.source = description
        self.board_roi = board_roi
        self.roi_on = roi_on
        self.color_mode = color_mode
        self._update_status()

    def show_problem(self, text: str) -> None:
        self.noise_problem = ""  # the line is the camera's now
        self.camera_problem = shown(text)  # it names the --camera source, or quotes a file
        self.query_one("#vision-problem", Static).update(self.camera_problem)
        for view in self.query(ImageView):
            if view.image is None:
                view.placeholder = "no image (see right)"  # 20 columns: whole in an 80-column view
                view.refresh()

    def show_stats(self, line: str) -> None:
        if line != self.stats_line:  # a fixed height: a repaint, no layout
            self.query_one("#vision-stats", Static).update(line, layout=False)
        self.stats_line = line

    def show_result(self, result: VisionResult, recorded=None) -> None:
        """A new frame's result (or the same frame with a new noise threshold); in a replay with
        the objects, numbers and modes the live pane showed (`recorded`)."""
        self.recorded = recorded
        if recorded is not None and recorded.settings_recorded:
            self._show_recorded_modes(recorded)
        elif self.min_area_chosen and result.params.min_area_px != self.min_area_px:
            result = result.with_min_area(self.min_area_px)  # no flicker back to the old count
        first = self.result is None or self.result.gray.shape != result.gray.shape
        self.result = result
        self.shown_count += 1
        if first:  # the frame size is known now: does the calibration (the background) fit it?
            self._show_calibration_text()
            self._frame_size_known(result.gray.shape)
        if self.query_one("#vision-switcher", ContentSwitcher).current == "vision-views":
            self._show_views(result)
        self._update_status()
        histogram = self.query_one("#vision-histogram", Static)
        width = min(HISTOGRAM_WIDTH, histogram.content_size.width or HISTOGRAM_WIDTH)  # 80 columns: narrower
        bars = max(2, (histogram.content_size.height or HISTOGRAM_ROWS) - 1)  # 80x24: a row less
        histogram.update(  # a fixed height: no layout
            histogram_text(self.shown_histogram(result), self._shown_numbers(result)[0], width, bars), layout=False)
        field = self.query_one("#vision-min-area", Input)
        if not field.has_focus:
            field.value = "auto" if result.min_area_auto else str(self._shown_numbers(result)[2])
        self._update_table(result)
        if self.query_one("#vision-switcher", ContentSwitcher).current == "vision-walk":
            self._update_walkthrough()

    def clear_result(self) -> None:
        """No frame yet (a replay went back before the camera ran): the pane as it opened."""
        self.result = self.recorded = None
        for view in self.query(ImageView):
            view.set_image(None)
        self.query_one("#vision-histogram", Static).update("", layout=False)
        table = self.query_one("#vision-objects", DataTable)
        table.clear()
        table.border_title = None
        self._update_status()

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
        lines = [f"[b]{shown(self.source)}[/]"]  # a path, or a recording's source
        if r is not None:
            rows, cols = r.gray.shape
            threshold, count, min_area_px, noise = self._shown_numbers(r)
            t = ("none" if threshold is None else f"z <= {threshold}") if r.params.threshold_mode == "otsu" \
                else THRESHOLD_NAMES[r.params.threshold_mode]
            lines.append(f"{cols}x{rows} px, threshold {t}")
            lines.append(f"[b reverse] objects {count} [/]")
            lines.append(noise_line(noise, min_area_px, r.min_area_auto))
            if counts := dropped_counts_text(filter_drops(r)):
                lines.append(f"dropped: {counts}")
        lines.append(f"ROI {roi}")
        lines.append(f"colour mode {'on' if self.color_mode else 'off'}, "
                     f"undistort {'on' if self.undistort_on else 'off'}")
        lines.append(self.filters_status())
        text, status = "\n".join(lines), self.query_one("#vision-status", Static)
        if text != self.status_text:
            status.update(text, layout=needs_layout(self.status_text, text, status.content_size.width))
            self.status_text = text

    def _update_table(self, result: VisionResult) -> None:
        table = self.query_one("#vision-objects", DataTable)
        cursor_row = table.cursor_row  # the rows are redrawn every frame: keep the chosen one
        table.clear()
        rows = self.recorded_rows(MAX_TABLE_ROWS) if self.recorded is not None else [
            object_cells(obj.id, _swatch(obj.color_bgr), obj.area_px, *obj.centroid_rc, self.world_of(*obj.centroid_rc))
            for obj in result.objects[:MAX_TABLE_ROWS]]
        for row in rows:
            table.add_row(*row)
        hidden = self._shown_numbers(result)[1] - MAX_TABLE_ROWS
        if hidden > 0:
            table.add_row("", "", f"+{hidden}", "", "", "", " more")
        for row in dropped_rows(filter_drops(result)):  # greyed, with their reason
            table.add_row(*row)
        table.border_title = result.params.mode_text
        if table.row_count:
            table.move_cursor(row=min(cursor_row, table.row_count - 1), animate=False)

    # -------------------------------------------------- lab 6: the calibration
    def show_calibration(self, calibration, problem: str = "") -> None:
        """The calibration in use (None: none, and `problem` says why when a file did not load)."""
        self.calibration, self.calibration_problem = calibration, problem
        if self.undistort_on and (calibration is None or calibration.intrinsics is None):
            self.undistort_on = False
            self.post_message(VisionControl({"undistort": None}))
        elif self.undistort_on:
            self.post_message(VisionControl({"undistort": calibration.intrinsics}))
        self._show_calibration_text()
        self.mapping_fixed()  # no stale "pick and place needs a calibration" once there is one
        self._send_block_edge()
        self._update_status()
        if self.result is not None:
            self._update_table(self.result)

    def _show_calibration_text(self) -> None:
        shape = None if self.result is None else self.result.gray.shape[:2]
        self.query_one("#vision-calibration", Static).update(
            calibration_text(self.calibration, self.calibration_problem, shape))

    def _mapping_problem(self) -> str:
        """Why pixels cannot become world points now ("" when they can)."""
        cal = self.calibration
        if cal is None or cal.world is None:
            return NOT_MAPPED.format(hint=wizard_hint())
        return size_mismatch(cal, None if self.result is None else self.result.gray.shape[:2])

    def world_of(self, row: float, col: float) -> tuple[float, float] | None:
        """World (x_w, y_w) cm of a pixel at the block-top plane, or None (no usable calibration)."""
        if self._mapping_problem():
            return None
        x_cm, y_cm = self.calibration.image_to_world(row, col)
        return float(x_cm), float(y_cm)

    @on(events.Click, "#vision-walk-text")
    def _walk_clicked(self, event: events.Click) -> None:
        """A click on a scan grid centres the crop on that pixel (line 2 on are the grid rows)."""
        crop = self.walk_crop
        if self.result is None or crop is None:
            return
        rows, cols = crop[2] - crop[0] + 1, crop[3] - crop[1] + 1
        offset = event.get_content_offset(self.query_one("#vision-walk-text"))
        if offset is None:
            return
        row, x = offset.y - 2, offset.x
        col = x // 2 if x < 2 * cols else (x - 2 * cols - 4) // 2
        if not (0 <= row < rows and 0 <= col < cols):
            return
        self.walk_crop = moved_crop(crop, row - rows // 2, col - cols // 2, self.result.gray.shape)
        self._update_walkthrough()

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
        self.walk_crop = None  # the walk-through now shows the crop around the click
        for view in self.query(ImageView):
            view.set_marker((row, col))
        obj = r.object_at(row, col)
        title = dict(VIEWS)[message.view]
        what = (f"object {obj.id} {_swatch(obj.color_bgr)} {obj.area_px} px, centroid "
                f"({obj.centroid_rc[0]:.1f}, {obj.centroid_rc[1]:.1f})" if obj is not None
                else dropped_text(dropped_at(r, row, col), bool(r.mask[row, col])))
        self.last_click = f"{title} (row {row}, col {col}): {what}"
        self.query_one("#vision-click", Static).update(
            f"{self.last_click}\n{world_text(self.world_of(row, col))}")
        if message.button == LEFT_BUTTON:
            self.ask_pick(obj, row, col)
        elif message.button == RIGHT_BUTTON:
            self.ask_place(row, col)

    # The pick-and-place line (app/panes/vision_pick.py), recorded (`/app/pane_state`, issue 15): its refusals are shown only here.
    def shown_states(self) -> tuple[PaneState, ...]:
        return (PaneState(PICK_STATE_KEY, (("line", str(self.query_one("#vision-pick", Static).content)),)),)

    def restore_state(self, state: PaneState) -> None:
        if state.pane == PICK_STATE_KEY:
            self.query_one("#vision-pick", Static).update(recorded_line(state.get("line")))

    # -------------------------------------------------- lab 6: the object table
    @on(DataTable.RowSelected, "#vision-objects")
    def _row_selected(self, event: DataTable.RowSelected) -> None:
        """Enter on a row of the object table: pick that block, then the cursor is on it."""
        event.stop()
        r = self.result
        if r is None or event.cursor_row >= min(len(r.objects), MAX_TABLE_ROWS):
            return
        obj = r.objects[event.cursor_row]
        row, col = (int(round(v)) for v in obj.centroid_rc)
        self._set_cursor((row, col))
        self.ask_pick(obj, row, col)
        self.focus()  # the arrows now move the cursor to the place spot

    def action_toggle_undistort(self) -> None:
        cal = self.calibration
        if not self.undistort_on and (cal is None or cal.intrinsics is None):
            self.noise_problem = ""
            self.query_one("#vision-problem", Static).update(
                "undistort: the calibration has no camera intrinsics; make them with the intrinsics "
                "wizard or `rhino-lab calibrate camera IMAGE...` (nothing changed)")
            return
        self.noise_problem = ""
        self.query_one("#vision-problem", Static).update("")
        self.undistort_on = not self.undistort_on
        self.post_message(VisionControl({"undistort": cal.intrinsics if self.undistort_on else None}))
        self._update_status()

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
        self._clear_noise_problem()
        self.post_message(VisionControl({"min_area_px": value}))
        if self.recorded is not None and self.recorded.settings_recorded:
            return  # a replay shows the recorded noise threshold (the screen says so)
        self.min_area_chosen, self.min_area_px = True, value
        if self.result is not None:
            self.show_result(self.result.with_min_area(value))

    @on(Input.Submitted, "#vision-min-area")
    def _typed_min_area(self, event: Input.Submitted) -> None:
        try:
            value = parse_min_area(event.value)
        except ValueError as exc:
            self.noise_problem = shown(exc)  # it quotes what was typed
            self.query_one("#vision-problem", Static).update(self.noise_problem)
            return
        self.apply_min_area(value)
        self.focus()

    @on(Input.Changed, "#vision-min-area")
    def _editing_min_area(self, event: Input.Changed) -> None:
        """The field's error goes once it holds a threshold again (enter still applies it)."""
        try:
            parse_min_area(event.value)
        except ValueError:
            return
        self._clear_noise_problem()

    def _clear_noise_problem(self) -> None:
        """The camera's problem again where the noise field's error was (the line shows both)."""
        if self.noise_problem:
            self.query_one("#vision-problem", Static).update(self.camera_problem)
        self.noise_problem = ""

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

    def action_toggle_pixels(self) -> None:
        """True pixels (app/widgets/pixel_view.py) or the text views, for all four views."""
        views = list(self.query(ImageView))
        on = not views[0].pixels if views else False
        if not all(view.set_pixels(on) for view in views):
            self.notify(f"true pixels are not available here: {shown(pixel_view.reason())}. The views stay in text.",
                        severity="warning")
            return
        found = pixel_view.support()
        self.notify(f"views: {'true pixels, ' + found.name if on and found else 'text (f: finer)'}")

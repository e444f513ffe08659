"""The world calibration wizard (lab 6.4.2): pixels to the table, step by step, then beyond the lab.

Steps (pageup / pagedown, or the buttons): 1 the model of appendix C.3 and
its principal point; 2 beta from two blocks a ruler distance apart; 3 theta
from two blocks on a line parallel to the world y axis; 4 T_x, T_y from two
blocks' measured world coordinates; 5 the inverse equations x_w(r, c),
y_w(r, c) with the numbers; 6 beyond the lab: any N >= 2 correspondences
(typed, or the robot as the ruler), the least-squares fit with every residual,
the homography (N >= 4), both compared; the automatic calibration on the robot.

The wizard works on one held camera frame (`u` takes a new one): the table of
objects does not move while blocks are chosen, and the gripper held over a
block (the robot as the ruler) does not hide it. The pendant's jog keys work
here too (the session's jog and grip). It holds the session, never the screen:
save (ctrl+s) writes the calibration file and puts it in use (`CalibrationSession.use`,
which the main screen hears); `dismiss` returns the file last saved, or None.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.screen import Screen
from textual.widgets import Button, ContentSwitcher, DataTable, Footer, Input, Static

from app import keymap
from app.lab.notes import note
from app.safe_text import shown
from app.screens.wizard_common import (
    PENDANT_BINDINGS,
    FrameFeed,
    HeldFrame,
    PendantKeys,
    draw_marks,
    save_calibration_flow,
)
from app.screens.world_auto import AutoDone, AutoProgress, AutoRun
from app.screens.world_model import (
    PAIR_STEPS,
    STEPS,
    Fits,
    Pick,
    Point,
    fit_points,
    fit_text,
    model_text,
)
from app.screens.world_set_out import LabSetOut
from app.screens.world_steps import LabSteps, compose_steps
from app.widgets.click_table import ChoosingTable
from app.widgets.image_view import ImageView
from rhino.numbers import fixed
from vision.calibration.lab_steps import (
    inverse_equations,
    lab_model_from_steps,
)
from vision.calibration.world import (
    WorldFit,
)
from vision.camera_model import CameraModel

if TYPE_CHECKING:
    from app.lab.session import LabSession

class WorldWizard(LabSteps, LabSetOut, PendantKeys, Screen[Path | None]):
    """See the module docstring."""

    CSS_PATH = "world_wizard.tcss"
    BINDINGS = [
        Binding(keymap.WIZARD_NEXT_KEY, "step(1)", "Next step", priority=True),
        Binding(keymap.WIZARD_BACK_KEY, "step(-1)", "Back", priority=True),
        Binding("1", "choose(0)", "Block 1", show=False),
        Binding("2", "choose(1)", "Block 2", show=False),
        Binding(keymap.WIZARD_NEW_FRAME_KEY, "new_frame", "New frame"),
        Binding(keymap.WIZARD_ADD_POINT_KEY, "add_point", "Add point", show=False),
        Binding(keymap.WIZARD_RULER_KEY, "ruler", "Robot ruler", show=False),
        Binding("delete", "remove_point", "Remove point", show=False),
        Binding(keymap.WIZARD_MODEL_KEY, "toggle_model", "Model to save", show=False),
        Binding(keymap.WIZARD_AUTO_KEY, "auto", "Auto calibration", show=False),
        Binding(keymap.WIZARD_SET_OUT_KEY, "set_out", "Set out blocks", show=False),
        Binding(keymap.WIZARD_SAVE_KEY, "save", "Save"),
        Binding("escape", "close", "Close / stop"),
        *PENDANT_BINDINGS,
    ]

    class FrameArrived(Message):
        """The camera thread has a new frame for the wizard (take it from the feed)."""

    def __init__(self, lab: LabSession) -> None:
        super().__init__()
        self.lab = lab
        self.saved: Path | None = None  # the calibration file last saved (what `dismiss` returns)
        self.block_top_cm = lab.robot.config.scene.block_size_cm
        self.frame: HeldFrame | None = None
        self.feed: FrameFeed | None = None
        self.step_index = 0
        self.pairs: dict[str, list[Pick | None]] = {s: [None, None] for s in PAIR_STEPS}
        self.next_slot: dict[str, int] = dict.fromkeys(PAIR_STEPS, 0)
        self.results: dict[str, object] = {}  # step -> LabStep
        self.steps_camera: CameraModel | None = None
        self.translation_points: tuple[tuple, tuple] = ((), ())
        self.points: list[Point] = []
        self.fits = Fits()
        self.save_model = "steps"  # steps | lab | homography
        self.auto = AutoRun(self)
        self._fit_error = False  # the fit's line shows what was wrong with the typed point

    # ------------------------------------------------------------ layout
    def compose(self) -> ComposeResult:
        yield Static("", id="wizard-title")
        with Horizontal(id="wizard-body"):
            with Vertical(id="wizard-left"):
                with ContentSwitcher(id="wizard-steps", initial="step-model"):
                    yield from compose_steps()
                yield Static("", id="wizard-save")
                with Horizontal(id="wizard-buttons"):
                    yield Button("Back (pgup)", id="wizard-back")
                    yield Button("Next (pgdn)", id="wizard-next", variant="primary")
                    yield Button("Save (ctrl+s)", id="wizard-save-button", variant="success")
            with Vertical(id="wizard-right"):
                yield ImageView("wizard", "held frame (u: new frame)", id="wizard-image")
                yield ChoosingTable(id="wizard-objects", cursor_type="row", zebra_stripes=True)
                yield Static("", id="wizard-status")
        yield Footer()

    def on_mount(self) -> None:
        objects = self.query_one("#wizard-objects", DataTable)
        for key, label in (("id", "id"), ("row", "row"), ("col", "col"), ("area", "area px"),
                           ("world", "x_w, y_w cm")):
            objects.add_column(label, key=key)
        points = self.query_one("#fit-points", DataTable)
        for key, label in (("n", "#"), ("obj", "obj"), ("rc", "row, col"), ("xy", "x_w, y_w cm"),
                           ("src", "from"), ("lab", "lab res cm"), ("hom", "H res cm")):
            points.add_column(label, key=key)
        self.feed = FrameFeed(self.lab.bus, lambda: self.post_message(self.FrameArrived()))
        self.show_step(0)
        self.query_one("#wizard-status", Static).update("waiting for a camera frame...")
        objects.focus()

    def on_unmount(self) -> None:
        self.auto.stop()
        if self.feed is not None:
            self.feed.close()

    # ------------------------------------------------------------ frames
    def on_world_wizard_frame_arrived(self, message: FrameArrived) -> None:
        if self.feed is None:
            return
        if self.feed.count < self._fresh_from:
            return  # read before the blocks were set out: wait for one read after
        held = self.feed.take()
        if held is not None and (self.frame is None or self._want_frame):
            self.hold_frame(held)

    _want_frame = False
    _fresh_from = 0  # the feed's count from which a frame was read wholly after the last request

    _frame_note = ""  # said with the next frame held (what the set-out did)

    def action_new_frame(self, note: str = "") -> None:
        """Hold the next frame read wholly after now (the second to arrive: see `FrameFeed.count`)."""
        if self.feed is not None:
            self._fresh_from = self.feed.count + 2
        self._want_frame = True
        self._frame_note = note
        self.query_one("#wizard-status", Static).update(shown(f"{note}; " if note else "") + "taking a new frame...")

    def hold_frame(self, held: HeldFrame) -> None:
        """Work on this frame (the camera's newest, or one a test gives)."""
        self._want_frame = False
        self.frame = held
        table = self.query_one("#wizard-objects", DataTable)
        table.clear()
        for obj in held.objects:
            table.add_row(str(obj.label), fixed(obj.centroid_row, 1), fixed(obj.centroid_col, 1),
                          str(obj.area_px), "", key=str(obj.label))
        note, self._frame_note = self._frame_note, ""
        self.query_one("#wizard-status", Static).update(
            f"{len(held.objects)} objects in the held frame ({held.cols_px}x{held.rows_px}); u takes a new one"
            + (f"\n{shown(note)}" if note else ""))
        self.query_one("#model-text", Static).update(model_text(held.rows_px, held.cols_px, self.block_top_cm))
        self.recompute()

    # ------------------------------------------------------------ navigation
    @property
    def step(self) -> str:
        return STEPS[self.step_index][0]

    def show_step(self, index: int) -> None:
        self.step_index = max(0, min(len(STEPS) - 1, index))
        name, title = STEPS[self.step_index]
        self.query_one("#wizard-steps", ContentSwitcher).current = f"step-{name}"
        self.query_one("#wizard-title", Static).update(
            f"[b]World calibration[/] (lab 6.4.2)   step {self.step_index + 1} of {len(STEPS)}: {title}")
        self.query_one("#wizard-back", Button).disabled = self.step_index == 0
        self.query_one("#wizard-next", Button).disabled = self.step_index == len(STEPS) - 1
        self.draw_image()

    def action_step(self, offset: int) -> None:
        self.show_step(self.step_index + offset)

    @on(Button.Pressed, "#wizard-back")
    def _back(self) -> None:
        self.action_step(-1)

    @on(Button.Pressed, "#wizard-next")
    def _next(self) -> None:
        self.action_step(1)

    @on(Button.Pressed, "#wizard-save-button")
    def _save_button(self) -> None:
        self.action_save()

    def action_close(self) -> None:
        if self.auto.running:
            self.auto.stop()
            return
        self.dismiss(self.saved)

    # ------------------------------------------------------------ choosing blocks
    def selected_object(self):
        table = self.query_one("#wizard-objects", DataTable)
        if self.frame is None or not table.row_count:
            return None
        return self.frame.objects[table.cursor_row] if table.cursor_row < len(self.frame.objects) else None

    def action_choose(self, slot: int) -> None:
        obj = self.selected_object()
        if obj is None:
            self.notify("no object to choose: the held frame has none (u takes a new frame)", severity="warning")
            return
        if self.step not in PAIR_STEPS:
            self.notify("blocks 1 and 2 are chosen in steps 2 to 4 (beta, theta, T)", severity="warning")
            return
        self.pairs[self.step][slot] = Pick(obj.label, obj.centroid_row, obj.centroid_col)
        self.next_slot[self.step] = 1 - slot
        self.recompute()

    @on(DataTable.RowSelected, "#wizard-objects")
    def _object_selected(self, event: DataTable.RowSelected) -> None:
        """Enter or a click on a row: the block fills the next of the step's two slots."""
        if self.step in PAIR_STEPS:
            self.action_choose(self.next_slot[self.step])
        elif self.step == "fit":
            self.query_one("#fit-x", Input).focus()

    # ------------------------------------------------------------ the lab's steps
    @on(Input.Changed)
    def _input_changed(self, event: Input.Changed) -> None:
        if event.input.id in ("beta-distance", "t-x1", "t-y1", "t-x2", "t-y2"):
            self.recompute()
        elif event.input.id in ("fit-x", "fit-y") and self._fit_error:
            # The error enter showed is about the point as it was: the fit once it is a
            # number, else what enter would say now (never a stale error).
            typed = self._typed_point()
            if isinstance(typed, str):
                self._show_fit_error(typed)
            else:
                self._update_fit()

    def _show_fit_error(self, text: str) -> None:
        self._fit_error = True
        self.query_one("#fit-result", Static).update(f"[red]{shown(text)}[/]")  # it quotes what was typed

    def recompute(self) -> None:
        """Every step from its inputs (each depends only on the ones before it)."""
        for step in PAIR_STEPS:
            self.query_one(f"#{step}-pair", Static).update(self._pair_line(step))
        self._show_result("beta", self._beta())
        self._show_result("theta", self._theta())
        self._show_result("translation", self._translation())
        self._update_inverse()
        self._update_fit()
        self.show_warnings()

    def _show_result(self, step: str, outcome) -> None:
        widget = self.query_one(f"#{step}-equation", Static)
        if isinstance(outcome, str):
            self.results.pop(step, None)
            widget.update(f"[red]{shown(outcome)}[/]" if outcome else "")
            return
        self.results[step] = outcome
        widget.update(outcome.equation)

    def _update_inverse(self) -> None:
        widget = self.query_one("#inverse-text", Static)
        missing = [name for name, step in (("β", "beta"), ("θ", "theta"), ("T", "translation"))
                   if step not in self.results]
        if missing or self.frame is None:
            self.steps_camera = None
            widget.update(f"[red]{', '.join(missing) or 'a frame'} first (steps 2 to 4)[/]")
            return
        self.steps_camera = lab_model_from_steps(self.results["beta"], self.results["theta"],
                                                 self.results["translation"], self.frame.rows_px, self.frame.cols_px)
        x_eq, y_eq = inverse_equations(self.steps_camera)
        widget.update(
            "[b]Solved for the world point[/] (x_c = (r - O_r)/β, y_c = (c - O_c)/β, then Rz(-θ)):\n\n"
            f"{x_eq}\n\n{y_eq}\n "
            "These go in onMouse() (lab 6.4.2 step 7); the objects table shows each block's x_w, y_w.")

    # ------------------------------------------------------------ beyond the lab
    def _typed_point(self) -> tuple[float, float] | str:
        x = self._number("fit-x", "x_w (cm)")
        y = self._number("fit-y", "y_w (cm)")
        for v in (x, y):
            if isinstance(v, str):
                return v
        return x, y

    @on(Input.Submitted, "#fit-x")
    def _x_submitted(self) -> None:
        self.query_one("#fit-y", Input).focus()

    @on(Input.Submitted, "#fit-y")
    def _y_submitted(self) -> None:
        self.action_add_point()

    def _add(self, x_cm: float, y_cm: float, source: str) -> None:
        obj = self.selected_object()
        if obj is None:
            self.notify("choose a block in the objects table first", severity="warning")
            return
        same = next((i for i, p in enumerate(self.points) if p.label == obj.label
                     and (p.row, p.col) == (obj.centroid_row, obj.centroid_col)), None)
        point = Point(obj.label, obj.centroid_row, obj.centroid_col, x_cm, y_cm, source)
        if same is not None:
            self.points[same] = point  # measured again: the new world point replaces the old
        else:
            self.points.append(point)
        self._update_fit()

    def action_add_point(self) -> None:
        if self.step != "fit":
            self.show_step(len(STEPS) - 1)
            return
        typed = self._typed_point()
        if isinstance(typed, str):
            self._show_fit_error(typed)
            return
        self._add(*typed, "typed")
        self.query_one("#fit-x", Input).value = ""
        self.query_one("#fit-y", Input).value = ""
        self.query_one("#wizard-objects", DataTable).focus()

    def action_ruler(self) -> None:
        """The robot as the ruler: the tool's world (x, y) from FK of the current counts."""
        if self.step != "fit":
            self.show_step(len(STEPS) - 1)
        snap = self.lab.robot.latest
        if snap is None or snap.pose is None:
            self.notify("the robot as ruler: no counts from the controller yet", severity="warning")
            return
        if self.lab.robot.moving:
            self.notify("the arm is still moving: wait for it to stop, then press r (nothing added)",
                        severity="warning")
            return
        x, y, _ = snap.pose.position_world_cm
        self._add(x, y, "robot")

    def action_remove_point(self) -> None:
        table = self.query_one("#fit-points", DataTable)
        if self.step == "fit" and self.points and table.cursor_row < len(self.points):
            del self.points[table.cursor_row]
            self._update_fit()

    def _update_fit(self) -> None:
        self._fit_error = False
        table = self.query_one("#fit-points", DataTable)
        row = table.cursor_row
        table.clear()
        result = self.query_one("#fit-result", Static)
        if self.frame is None and not self.points:
            result.update("")
            self._update_save_line()
            return
        rows_px, cols_px = (self.frame.rows_px, self.frame.cols_px) if self.frame else (480, 640)
        self.fits = fits = fit_points(self.points, rows_px, cols_px) if self.points else Fits()
        for i, p in enumerate(self.points):
            cells = [str(i + 1), f"#{p.label}", f"{p.row:.1f}, {p.col:.1f}", f"{p.x_cm:.2f}, {p.y_cm:.2f}",
                     p.source]
            for fit in (fits.lab, fits.homography):
                if fit is None:
                    cells.append("-")
                else:
                    mark = " ◀ worst" if i == fit.worst_index and len(self.points) > 2 else ""
                    cells.append(f"{fit.residuals_cm[i]:.3f}{mark}")
            table.add_row(*cells)
        if self.points:
            table.move_cursor(row=min(row, len(self.points) - 1))
        result.update(fit_text(fits, len(self.points)))
        if self.save_model == "lab" and fits.lab is None or self.save_model == "homography" and fits.homography is None:
            self.save_model = "steps"
        if self.save_model == "steps" and self.steps_camera is None and fits.lab is not None:
            self.save_model = "lab"
        self._update_save_line()
        self.draw_image()

    # ------------------------------------------------------------ the model to save
    def world_fit(self) -> WorldFit | None:
        """The model the save writes."""
        if self.save_model == "lab":
            return self.fits.lab
        if self.save_model == "homography":
            return self.fits.homography
        return self.steps_fit()

    def steps_fit(self) -> WorldFit | None:
        """The lab steps' model, with the residuals of the two points measured in step 4."""
        if self.steps_camera is None or "translation" not in self.results:
            return None
        pixels, world = self.translation_points
        return WorldFit("lab", self.steps_camera, None, pixels, world, (0.0,) * len(pixels), 0.0, 0).with_residuals()

    def action_toggle_model(self) -> None:
        order = [m for m, ok in (("steps", self.steps_camera is not None), ("lab", self.fits.lab is not None),
                                 ("homography", self.fits.homography is not None)) if ok]
        if not order:
            self.notify("no model yet: do the lab's steps 2 to 4, or add points in step 6", severity="warning")
            return
        i = order.index(self.save_model) if self.save_model in order else -1
        self.save_model = order[(i + 1) % len(order)]
        self._update_save_line()

    def _update_save_line(self) -> None:
        names = {"steps": "the lab's steps (2 to 4)", "lab": "the least-squares lab model",
                 "homography": "the homography"}
        fit = self.world_fit()
        text = f"to save (o changes): {names[self.save_model]}"
        text += f", RMS {fit.rms_cm:.3f} cm" if fit is not None else ": not computed yet"
        self.query_one("#wizard-save", Static).update(text)
        self._update_objects_world(fit)

    def _update_objects_world(self, fit: WorldFit | None) -> None:
        if self.frame is None:
            return
        table = self.query_one("#wizard-objects", DataTable)
        for obj in self.frame.objects:
            text = ""
            if fit is not None:
                x, y = fit.image_to_world(obj.centroid_row, obj.centroid_col)
                text = f"{x:.2f}, {y:.2f}"
            table.update_cell(str(obj.label), "world", text)

    def action_save(self) -> None:
        fit = self.world_fit()
        if fit is None or self.frame is None:
            self.notify("nothing to save yet: do the lab's steps 2 to 4, or fit points in step 6",
                        severity="warning")
            return
        save_calibration_flow(self, world=fit, rows_px=self.frame.rows_px, cols_px=self.frame.cols_px,
                              block_top_cm=self.block_top_cm)

    # ------------------------------------------------------------ the image
    def draw_image(self) -> None:
        if self.frame is None:
            return
        if self.step in PAIR_STEPS:
            picks = [p for p in self.pairs[self.step] if p is not None]
            image = draw_marks(self.frame.image, [(p.row, p.col) for p in picks],
                               [str(i + 1) for i, p in enumerate(self.pairs[self.step]) if p is not None])
        elif self.step == "fit":
            worst = self.fits.lab.worst_index if self.fits.lab is not None and len(self.points) > 2 else -1
            colours = [(0, 0, 255) if i == worst else (0, 255, 0) for i in range(len(self.points))]
            image = draw_marks(self.frame.image, [(p.row, p.col) for p in self.points],
                               [str(i + 1) for i in range(len(self.points))], colours or [(0, 255, 0)])
        else:
            image = self.frame.image
        self.query_one(ImageView).set_image(image)

    # ------------------------------------------------------------ automatic calibration
    def action_auto(self) -> None:
        self.auto.start()

    def on_auto_progress(self, message: AutoProgress) -> None:
        self.query_one("#fit-result", Static).update(message.text)
        note(self.lab, message.text)

    def on_auto_done(self, message: AutoDone) -> None:
        if message.fit is None:
            text = f"automatic calibration: {shown(message.problem)}"
            self.query_one("#fit-result", Static).update(f"[red]{text}[/]")
            note(self.lab, text, "warning")
            return
        self.use_auto_fit(message.fit)
        note(self.lab, f"automatic calibration: RMS {message.fit.rms_cm:.3f} cm")

    def use_auto_fit(self, fit: WorldFit) -> None:
        """The automatic calibration's fit becomes the points (from 'auto') and the model to save."""
        self.points = [Point(0, r, c, x, y, "auto") for (r, c), (x, y) in zip(fit.pixels_rc, fit.world_cm,
                                                                              strict=True)]
        self.save_model = "lab"
        self.show_step(len(STEPS) - 1)
        self._update_fit()


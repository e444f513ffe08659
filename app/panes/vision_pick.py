"""The Vision pane's lab 6 part: pixels to world, click to pick and place; messages and texts.

The pane posts `PickPlaceAsk` (a pick of the object under a left click, or
a place at the pixel of a right click; the keyboard's enter does the same)
and `PickPlaceControl` (pause, resume, stop); the main screen turns the
pixels into world points with the session's calibration and publishes the
request on the bus for the motion side. The texts here are pure functions,
tested without an app.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from textual.message import Message
from textual.widgets import Static

from app import keymap
from app.lab.calibration_session import CALIBRATE_CLI
from app.safe_text import shown
from app.widgets.image_view import ImageView
from vision.objects import VisionObject

PLANE_NOTE = "x_w, y_w at the block-top plane (all blocks one height)"
NO_OBJECT = "pick: no block under the click at (row {row}, col {col}): left click on a block (its peg)"
NOT_MAPPED = "pick and place needs a calibration (pixels -> world): " + "{hint}"
PROGRESS_WIDTH = 12  # cells of the text progress bar
PICK_STATE_KEY = "vision-pick"  # the pick-and-place line's `/app/pane_state`
PLACE_HINT = "\n[dim]right click a free spot (or the cursor and enter) to place it[/]"  # after a pick


@dataclass
class PickPlaceAsk(Message):
    """Pick the object at (row, col) (its centroid), or place the held block at (row, col).

    `objects` are the frame's vision objects, which the one pick rule
    (vision/pick_rule.py) reads: the object picked, and the blocks a place
    keeps clear of (no block set down on or beside another)."""

    kind: str  # "pick" or "place"
    row: float
    col: float
    object_id: int | None = None
    objects: tuple[VisionObject, ...] = field(default_factory=tuple)


@dataclass
class PickPlaceControl(Message):
    """Pause, resume or stop the pick-and-place run."""

    action: str  # pause | resume | stop


def wizard_hint() -> str:
    """How to make a calibration: the wizard's key (once there is one) or the command line.

    >>> "rhino-lab calibrate world" in wizard_hint()
    True
    """
    key = getattr(keymap, "WORLD_WIZARD_KEY", None)  # the wizards' key, where they are merged in
    wizard = f"press {key} for the calibration wizard, or run " if key else "run "
    return f"{wizard}`{CALIBRATE_CLI}` and restart with --calibration FILE"


def calibration_text(calibration, problem: str, frame_shape: tuple[int, int] | None) -> str:
    """The pane's calibration lines: what maps pixels to world, or how to make a calibration.

    >>> print(calibration_text(None, "", None).splitlines()[0])
    no calibration: world coordinates need one
    >>> print(calibration_text(None, "cal.toml: world.beta_px_per_cm: not a number", None).splitlines()[0])
    [red]calibration not loaded: cal.toml: world.beta_px_per_cm: not a number[/]
    """
    if calibration is None or calibration.world is None:
        head = f"[red]calibration not loaded: {shown(problem)}[/]" if problem else (
            "no calibration: world coordinates need one" if calibration is None
            else "the calibration has no world model (intrinsics only)")
        return f"{head}\n[dim]{wizard_hint()}[/]"
    world = calibration.world
    if world.model == "lab" and world.camera is not None:
        cam = world.camera
        model = f"lab, beta {cam.beta_px_per_cm:.2f} px/cm, theta {cam.theta_deg:.2f} deg"
    else:
        model = f"{world.model} model"
    lines = [f"calibration: {model}, rms {world.rms_cm:.2f} cm",
             f"{PLANE_NOTE}, z = {calibration.block_top_cm:g} cm"]
    mismatch = size_mismatch(calibration, frame_shape)
    if mismatch:
        lines.append(f"[red]{mismatch}[/]")
    return "\n".join(lines)


def size_mismatch(calibration, frame_shape: tuple[int, int] | None) -> str:
    """Why the calibration does not fit the camera's frames ("" when it does).

    >>> from types import SimpleNamespace as C
    >>> size_mismatch(C(rows_px=480, cols_px=640), (480, 640)), size_mismatch(C(rows_px=480, cols_px=640), None)
    ('', '')
    >>> size_mismatch(C(rows_px=480, cols_px=640), (720, 1280))
    'the calibration is for 640x480 px frames, the camera gives 1280x720: calibrate again'
    """
    if calibration is None or frame_shape is None:
        return ""
    rows, cols = frame_shape
    if (calibration.rows_px, calibration.cols_px) == (rows, cols):
        return ""
    return (f"the calibration is for {calibration.cols_px}x{calibration.rows_px} px frames, "
            f"the camera gives {cols}x{rows}: calibrate again")


def world_text(world_cm: tuple[float, float] | None) -> str:
    """A world point for the click line.

    >>> world_text((31.25, -4.0)), world_text(None)
    ('world (31.2, -4.0) cm', 'world: no calibration')
    """
    if world_cm is None:
        return "world: no calibration"
    return f"world ({world_cm[0]:.1f}, {world_cm[1]:.1f}) cm"


def progress_text(progress) -> str:
    """A pick-and-place run's progress (a `RunProgress`) as one line with a text bar.

    >>> from rhino.tasks.run import RunProgress, RunState
    >>> progress_text(RunProgress("pick", RunState.RUNNING, 2, 5, "pick: descend"))
    '[b]running[/] ████▉······· 2/5 pick: descend'
    """
    filled = progress.fraction * PROGRESS_WIDTH
    whole = int(filled)
    bar = "█" * whole + ("▉" if filled - whole >= 0.5 and whole < PROGRESS_WIDTH else "")
    bar = bar.ljust(PROGRESS_WIDTH, "·")
    return f"[b]{progress.state}[/] {bar} {progress.index}/{progress.total} {shown(progress.message)}"


def stepped_cursor(cursor_rc: tuple[int, int], step_rc: tuple[float, float], direction: tuple[int, int],
                   shape: tuple[int, int]) -> tuple[int, int]:
    """The keyboard cursor moved `direction` (rows, cols) cells of `step_rc` pixels, kept in the image.

    >>> stepped_cursor((240, 320), (16.0, 11.0), (1, 0), (480, 640))
    (256, 320)
    >>> stepped_cursor((5, 630), (16.0, 11.0), (-1, 5), (480, 640))
    (0, 639)
    """
    row = cursor_rc[0] + direction[0] * math.ceil(step_rc[0])
    col = cursor_rc[1] + direction[1] * math.ceil(step_rc[1])
    return min(max(row, 0), shape[0] - 1), min(max(col, 0), shape[1] - 1)


class VisionPicking:
    """For `VisionPane`: asking to pick and place, the keyboard cursor over the views,
    and the pick-and-place line (recorded as the pane's state: its refusals are shown
    only here). Uses the pane's `result`, `calibration`, `_mapping_problem()` and
    `world_of()`."""

    pick_refusal_is_mapping = False  # the pick line is "needs a calibration" (or a size mismatch)

    def _objects(self) -> tuple[VisionObject, ...]:
        return () if self.result is None else tuple(self.result.objects)

    def ask_pick(self, obj, row: int, col: int) -> None:
        """Ask to pick `obj` (the object under the click or cursor; None: there is none).
        The keys go to the views after (the arrows move the cursor to the place spot)."""
        self.focus()
        if obj is None:
            self.show_pick_message(NO_OBJECT.format(row=row, col=col))
            return
        problem = self._mapping_problem()
        if problem:
            self.show_pick_message(problem, about_mapping=True)
            return
        r, c = (float(v) for v in obj.centroid_rc)
        self.post_message(PickPlaceAsk("pick", r, c, obj.id, self._objects()))

    def ask_place(self, row: int, col: int) -> None:
        self.focus()
        problem = self._mapping_problem()
        if problem:
            self.show_pick_message(problem, about_mapping=True)
            return
        self.post_message(PickPlaceAsk("place", float(row), float(col), None, self._objects()))

    def mapping_fixed(self) -> None:
        """A calibration now maps pixels to world: its refusal ("needs a calibration") goes."""
        if self.pick_refusal_is_mapping and not self._mapping_problem():
            self.show_pick_message("")

    def show_pick_message(self, text: str, about_mapping: bool = False) -> None:
        """A refusal or a note about pick and place (nothing moved); `about_mapping`: it is
        that pixels cannot become world points (it goes once a calibration maps them)."""
        self.pick_refusal_is_mapping = about_mapping
        self.pick_line = text
        self.query_one("#vision-pick", Static).update(f"[red]{shown(text)}[/]" if text else "")
        self.state_changed()

    def show_pick_place(self, progress, holding: bool) -> None:
        """The pick-and-place run's progress (a RunProgress), on the UI thread."""
        if not self.is_mounted:
            return
        self.pick_progress, self.holding = progress, holding
        self.pick_refusal_is_mapping = False
        self.pick_line = progress_text(progress)
        if progress.finished and holding:
            self.pick_line += PLACE_HINT
        self.query_one("#vision-pick", Static).update(self.pick_line)
        self.state_changed()

    def follow_holding(self, holding: bool) -> None:
        """Whether the gripper holds a block, from each robot snapshot: a pendant's ungrip or a
        home lets go of a picked block, and then a click picks again (no place is offered)."""
        if holding == self.holding:
            return
        self.holding = holding
        if not holding and self.pick_line.endswith(PLACE_HINT):
            self.pick_line = self.pick_line[: -len(PLACE_HINT)]
            self.query_one("#vision-pick", Static).update(self.pick_line)
        self.state_changed()

    def _set_cursor(self, cursor_rc: tuple[int, int]) -> None:
        self.cursor_rc = cursor_rc
        for view in self.query(ImageView):
            view.set_cursor(cursor_rc)
        world = world_text(self.world_of(*cursor_rc))
        self.query_one("#vision-click", Static).update(
            f"cursor (row {cursor_rc[0]}, col {cursor_rc[1]}), {world}")

    def action_cursor(self, d_rows: int, d_cols: int) -> None:
        r = self.result
        if r is None:
            return
        if self._walking():  # the arrows move the walk-through's crop (4 px, shift: 20 px)
            self.move_walk_crop(4 * d_rows, 4 * d_cols)
            return
        shape = r.gray.shape[:2]
        if self.cursor_rc is None:
            self._set_cursor((shape[0] // 2, shape[1] // 2))  # the first press shows it, mid-image
            return
        step = self.query_one("#view-color", ImageView).cell_size_px() or (1.0, 1.0)
        self._set_cursor(stepped_cursor(self.cursor_rc, step, (d_rows, d_cols), shape))

    def action_enter(self) -> None:
        """Over the views: place the held block at the cursor, or pick the block under it."""
        r = self.result
        if r is None:
            return
        if self.cursor_rc is None:
            self.action_cursor(0, 0)
            self.show_pick_message("move the cursor with the arrows (shift: bigger steps), then enter")
            return
        row, col = self.cursor_rc
        if self.holding:
            self.ask_place(row, col)
        else:
            self.ask_pick(r.object_at(row, col), row, col)

    def action_pick_control(self, action: str) -> None:
        progress = self.pick_progress
        if action == "pause" and progress is not None and progress.state == "paused":
            action = "resume"
        self.post_message(PickPlaceControl(action))

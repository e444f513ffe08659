"""The lens calibration wizard (SH&V ch. 11, appendix C): camera matrix and distortion from a chessboard.

Enter the board (inner corners, e.g. 9x6, and the square's side in mm);
show it to the camera in many poses. The live view marks the corners found,
the coverage map counts where corners have been captured, `space` captures a
view (a PNG in the session's capture folder, and a lossless frame on the bus,
so the recording keeps it), `k` computes the camera matrix and distortion
(OpenCV, `vision.calibration.intrinsics`) with each view's reprojection error,
`x` drops (or takes back) the chosen view and refits, `ctrl+s` saves into
the calibration file (its world part is kept).

On the simulator (`--camera synthetic`) the camera shows a simulated
chessboard through a lens with known distortion, one pose of a fixed tour at
a time: `m` shows the next pose, and each capture moves to the next by itself.
Elsewhere the live camera's frames (from the bus) are used.

The wizard holds the session, never the screen: a saved calibration is put in
use through it (the main screen listens), and `dismiss` returns the file last
saved (None: nothing saved).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np
from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.screen import Screen
from textual.widgets import DataTable, Footer, Input, Static

from app import keymap
from app.lab.notes import note
from app.safe_text import shown
from app.screens.confirm import ConfirmScreen
from app.screens.wizard_common import FrameFeed, draw_marks, save_calibration_flow
from app.widgets.field import Field
from app.widgets.image_view import ImageView
from rhino.errors import RhinoError
from rhino.numbers import parse_decimal
from rhino.topics.bus import CAMERA_IMAGE
from rhino.topics.vision_messages import CameraFrame
from vision.calibration.errors import CalibrationError
from vision.calibration.intrinsics import (
    BoardSpec,
    calibrate_intrinsics,
    coverage_grid,
    find_corners,
    parse_board,
)

if TYPE_CHECKING:
    from app.lab.session import LabSession

LIVE_DETECT_S = 0.3  # corner search on live frames at most this often (tens of ms each, fast check)
SHADES = " ░▒▓█"


@dataclass(frozen=True, eq=False)
class View:
    """A captured view: its corners (K, 2) as (x = col, y = row), and the PNG it was saved as."""

    corners: np.ndarray
    path: Path | None


def capture_folder(lab: LabSession) -> Path:
    """Where captured frames go: beside the session's recording, or the user data folder.

    The recording `rhino-20260101-120000.mcap` gets `rhino-20260101-120000-captures/`.
    """
    recording = lab.session_bus.recording_path
    if recording is not None:
        return recording.with_name(recording.stem + "-captures")
    from recordings.session import default_record_dir

    return default_record_dir().parent / "captures" / time.strftime("rhino-%Y%m%d-%H%M%S")


def coverage_text(grid: np.ndarray) -> str:
    """The coverage map as shaded cells with counts: where corners have been seen.

    >>> print(coverage_text(np.array([[0, 3], [12, 40]])))
    [   0][░  3]
    [▒ 12][█ 40]
    """
    top = max(1, int(grid.max()))
    lines = []
    for row in grid:
        cells = []
        for n in row:
            shade = SHADES[min(len(SHADES) - 1, int(np.ceil(n / top * (len(SHADES) - 1))))] if n else " "
            cells.append(f"[{shade}{int(n):>3}]")
        lines.append("".join(cells))
    return "\n".join(lines)


def simulated_board(lab: LabSession, board: BoardSpec):
    """The chessboard the simulated camera shows (None when the camera is not the simulator's)."""
    if lab.settings.camera != "synthetic":
        return None
    from vision.calibration.chessboard import ChessboardScene
    from vision.sim_view import SimulatedView

    simulator = getattr(lab.robot.controller, "simulator", None)
    if simulator is None:
        return None
    view = SimulatedView(simulator, lab.robot.config)
    return ChessboardScene(view.intrinsics, board)


class IntrinsicsWizard(Screen[Path | None]):
    """See the module docstring."""

    CSS_PATH = "intrinsics_wizard.tcss"
    BINDINGS = [
        Binding(keymap.CAPTURE_KEY, "capture", "Capture"),
        Binding(keymap.NEXT_POSE_KEY, "next_pose", "Next pose"),
        Binding(keymap.CALIBRATE_KEY, "calibrate", "Calibrate"),
        Binding(keymap.DROP_VIEW_KEY, "drop", "Drop view"),
        Binding(keymap.WIZARD_SAVE_KEY, "save", "Save", priority=True),
        Binding("escape", "close", "Close"),
    ]

    class FrameArrived(Message):
        """A live camera frame is waiting in the feed."""

    def __init__(self, lab: LabSession) -> None:
        super().__init__()
        self.lab = lab
        self.saved: Path | None = None  # the calibration file last saved (what `dismiss` returns)
        self.board = BoardSpec()
        self.image: np.ndarray | None = None
        self.corners: np.ndarray | None = None
        self.views: list[View] = []
        self.dropped: set[int] = set()
        self.fit = None  # IntrinsicsFit
        self.fit_problem = ""
        self.board_scene = simulated_board(lab, self.board)
        self.feed: FrameFeed | None = None
        self._last_detect_s = 0.0
        self.folder: Path | None = None
        self._board_error = False  # the board line shows what was wrong with the fields

    # ------------------------------------------------------------ layout
    def compose(self) -> ComposeResult:
        yield Static("[b]Lens calibration[/] (camera intrinsics, SH&V ch. 11): a chessboard in many poses",
                     id="lens-title")
        with Horizontal(id="lens-body"):
            with Vertical(id="lens-left"):
                with Horizontal(classes="inputs"):
                    board = BoardSpec()  # the defaults: 9x6 inner corners, 25 mm squares
                    yield Field(f"{board.inner_cols}x{board.inner_rows}", placeholder="inner corners, COLSxROWS",
                                id="lens-board")
                    yield Field(f"{board.square_mm:g}", placeholder="square side, mm", id="lens-square")
                yield Static("", id="lens-board-status")
                yield Static("", id="lens-detect")
                yield Static("[b]coverage[/] (corners captured per part of the image)", classes="section-title")
                yield Static("", id="lens-coverage")
                yield DataTable(id="lens-views", cursor_type="row", zebra_stripes=True)
                yield Static("", id="lens-result")
            with Vertical(id="lens-right"):
                yield ImageView("lens", "live view: corners found", id="lens-image")
                yield Static("", id="lens-source")
        yield Footer()

    def on_mount(self) -> None:
        table = self.query_one("#lens-views", DataTable)
        for key, label in (("n", "#"), ("corners", "corners"), ("error", "error px"), ("file", "file")):
            table.add_column(label, key=key)
        if self.board_scene is not None:
            # The wizard draws the board itself and never reads the camera's frames: the
            # camera rests (rendering and analysing the table at 10 Hz costs about a core
            # here); closing the wizard hands the camera back to the pane shown.
            self.lab.camera.follow(False)
            self.query_one("#lens-source", Static).update(
                f"simulated chessboard, pose 1 of {len(self.board_scene.poses)} "
                f"({keymap.NEXT_POSE_KEY}: next pose; each capture moves on)")
            self.show_frame(self._render_pose())
        else:
            self.query_one("#lens-source", Static).update("live camera: hold the board in view")
            self.feed = FrameFeed(self.lab.bus, lambda: self.post_message(self.FrameArrived()))
        self._show_board()
        self.refresh_views()
        table.focus()

    def on_unmount(self) -> None:
        if self.feed is not None:
            self.feed.close()

    # ------------------------------------------------------------ frames
    def _render_pose(self) -> np.ndarray:
        # Seeded by the pose: the same pose is the same picture (tests, snapshots).
        return self.board_scene.render(np.random.default_rng(self.board_scene.pose_index))

    def on_intrinsics_wizard_frame_arrived(self, message: FrameArrived) -> None:
        held = self.feed.take() if self.feed is not None else None
        now = time.monotonic()
        if held is None or now - self._last_detect_s < LIVE_DETECT_S:
            return
        self._last_detect_s = now
        # This runs on the UI thread: OpenCV's full search takes over half a second on a
        # frame without a board; its fast check refuses such a frame in tens of ms.
        self.show_frame(held.image, fast_check=True)

    def show_frame(self, image: np.ndarray, fast_check: bool = False) -> None:
        """Find the board in a frame and show it with its corners marked."""
        self.image = image
        self.corners = find_corners(image, self.board, fast_check)
        detect = self.query_one("#lens-detect", Static)
        if self.corners is None:
            detect.update(f"[yellow]no {self.board.inner_cols}x{self.board.inner_rows} board in view[/]: "
                          "the whole board must be seen")
            marked = image
        else:
            detect.update(f"[green]{len(self.corners)} corners found[/]: {keymap.CAPTURE_KEY} captures this view")
            marked = draw_marks(image, [(y, x) for x, y in self.corners], colour_bgr=(0, 0, 255),
                                radius_px=max(3, image.shape[1] // 120))
        self.query_one(ImageView).set_image(marked)

    def action_next_pose(self) -> None:
        if self.board_scene is None:
            self.notify("the live camera shows what you hold in front of it: move the board", severity="warning")
            return
        self.board_scene.next_pose()
        self.query_one("#lens-source", Static).update(
            f"simulated chessboard, pose {self.board_scene.pose_index + 1} of {len(self.board_scene.poses)} "
            f"({keymap.NEXT_POSE_KEY}: next pose; each capture moves on)")
        self.show_frame(self._render_pose())

    # ------------------------------------------------------------ the board
    def _typed_board(self) -> BoardSpec:
        """The board the two fields describe, or ValueError/CalibrationError with what is wrong."""
        square_mm = parse_decimal(self.query_one("#lens-square", Input).value, "square side (mm)")
        return parse_board(self.query_one("#lens-board", Input).value, square_mm)

    @on(Input.Changed, "#lens-board, #lens-square")
    def _board_typed(self) -> None:
        """An error enter showed goes once the fields are a board again (enter still applies it)."""
        if self._board_error:
            try:
                self._typed_board()
            except (ValueError, CalibrationError):
                return
            self._show_board()

    @on(Input.Submitted, "#lens-board, #lens-square")
    def _board_submitted(self) -> None:
        try:
            board = self._typed_board()
        except (ValueError, CalibrationError) as exc:
            self._board_error = True
            self.query_one("#lens-board-status", Static).update(f"[red]{shown(exc)}[/] (the board stays {self._board_name()})")
            return
        if board == self.board:
            self._show_board()
            return

        def change(yes: bool | None) -> None:
            if not yes:
                self._show_board()
                return
            self.board = board
            self.views.clear()
            self.dropped.clear()
            self.fit, self.fit_problem = None, ""
            if self.board_scene is not None:
                self.board_scene = simulated_board(self.lab, board)
            self._show_board()
            self.refresh_views()
            if self.image is not None:
                self.show_frame(self._render_pose() if self.board_scene is not None else self.image)

        if self.views:
            n = len(self.views)
            self.app.push_screen(ConfirmScreen(
                f"The {n} captured view{'s' if n != 1 else ''} show the {self._board_name()} board; "
                f"a new board drops them. Change the board?", yes="Change"), change)
        else:
            change(True)

    def _board_name(self) -> str:
        return f"{self.board.inner_cols}x{self.board.inner_rows}, {self.board.square_mm:g} mm"

    def _show_board(self) -> None:
        self._board_error = False
        self.query_one("#lens-board-status", Static).update(
            f"board: {self._board_name()} squares ({self.board.inner_cols * self.board.inner_rows} inner corners); "
            "enter applies a change")

    # ------------------------------------------------------------ views
    def action_capture(self) -> None:
        if self.image is None or self.corners is None:
            self.notify("no board found in this frame: nothing captured (the whole board must be in view)",
                        severity="warning")
            return
        path = self._save_png(self.image, len(self.views) + 1)
        self.lab.bus.publish(CAMERA_IMAGE, CameraFrame(np.ascontiguousarray(self.image), captured=True))
        self.views.append(View(self.corners, path))
        note(self.lab, f"lens calibration: captured view {len(self.views)}" + (f" ({shown(path)})" if path else ""))
        self.refresh_views()
        if self.board_scene is not None:
            self.action_next_pose()

    def _save_png(self, image: np.ndarray, number: int) -> Path | None:
        from rhino.files import save_bytes_file

        if self.folder is None:
            self.folder = capture_folder(self.lab)  # one folder for the wizard's captures
        folder = self.folder
        path = folder / f"chessboard-{number:02d}.png"
        ok, data = cv2.imencode(".png", image)
        try:
            if not ok:
                raise RhinoError("the frame could not be encoded as PNG")
            folder.mkdir(parents=True, exist_ok=True)
            save_bytes_file(path, data.tobytes(), "captured frame", RhinoError)
        except (RhinoError, OSError) as exc:
            self.notify(f"view kept, but its PNG was not saved: {shown(exc)}", severity="warning")
            return None
        return path

    def selected_view(self) -> int | None:
        table = self.query_one("#lens-views", DataTable)
        return table.cursor_row if self.views and 0 <= table.cursor_row < len(self.views) else None

    def action_drop(self) -> None:
        index = self.selected_view()
        if index is None:
            self.notify("no view to drop: capture views first (space)", severity="warning")
            return
        self.dropped ^= {index}  # x again takes a dropped view back
        if self.fit is not None or self.fit_problem:
            self.action_calibrate()
        else:
            self.refresh_views()

    def action_calibrate(self) -> None:
        kept = [i for i in range(len(self.views)) if i not in self.dropped]
        rows_px, cols_px = self._image_size()
        try:
            self.fit = calibrate_intrinsics([v.corners for v in self.views], self.board, cols_px, rows_px, kept)
            self.fit_problem = ""
        except CalibrationError as exc:
            self.fit, self.fit_problem = None, str(exc)
        self.refresh_views()

    def _image_size(self) -> tuple[int, int]:
        if self.image is None:
            return 480, 640
        return int(self.image.shape[0]), int(self.image.shape[1])

    def refresh_views(self) -> None:
        table = self.query_one("#lens-views", DataTable)
        row = table.cursor_row
        table.clear()
        errors = dict(zip(self.fit.views, self.fit.view_errors_px, strict=True)) if self.fit else {}
        worst = self.fit.worst_view if self.fit else None
        for i, view in enumerate(self.views):
            if i in self.dropped:
                error = "dropped"
            elif i in errors:
                error = f"{errors[i]:.3f}" + (" ◀ worst" if i == worst and len(errors) > 1 else "")
            else:
                error = "-"
            table.add_row(str(i + 1), str(len(view.corners)), error, view.path.name if view.path else "(not saved)")
        if self.views:
            table.move_cursor(row=min(row, len(self.views) - 1))
        rows_px, cols_px = self._image_size()
        kept = [v.corners for i, v in enumerate(self.views) if i not in self.dropped]
        self.query_one("#lens-coverage", Static).update(coverage_text(coverage_grid(kept, cols_px, rows_px)))
        self.query_one("#lens-result", Static).update(self._result_text())

    def _result_text(self) -> str:
        n = len(self.views) - len(self.dropped)
        if self.fit_problem:
            return f"[red]{self.fit_problem}[/]"
        if self.fit is None:
            return (f"{n} view{'s' if n != 1 else ''} captured; {keymap.CALIBRATE_KEY} computes the camera "
                    "matrix and distortion")
        cam = self.fit.intrinsics
        m = cam.camera_matrix
        k1, k2, p1, p2, k3 = cam.distortion
        return (
            f"[b]camera matrix[/] ({len(self.fit.views)} views, RMS {cam.rms_px:.3f} px)\n"
            + "".join(f"  [{m[3 * i]:8.2f} {m[3 * i + 1]:8.2f} {m[3 * i + 2]:8.2f}]\n" for i in range(3))
            +
            f"[b]distortion[/] k1 {k1:.4f} k2 {k2:.4f} p1 {p1:.4f} p2 {p2:.4f} k3 {k3:.4f}\n"
            f"{keymap.DROP_VIEW_KEY} drops the chosen view (the worst is marked) and refits; "
            f"{keymap.WIZARD_SAVE_KEY} saves"
        )

    # ------------------------------------------------------------ save, close
    def action_save(self) -> None:
        if self.fit is None:
            self.notify(f"nothing to save yet: capture views and compute ({keymap.CALIBRATE_KEY})",
                        severity="warning")
            return
        cam = self.fit.intrinsics
        save_calibration_flow(self, intrinsics=cam, rows_px=cam.rows_px, cols_px=cam.cols_px,
                              block_top_cm=self.lab.robot.config.scene.block_size_cm)

    def action_close(self) -> None:
        self.dismiss(self.saved)

"""What both calibration wizards share: the camera's frames, marks drawn on them, saving.

- `FrameFeed`: the newest camera frame and the objects found in it, from the
  bus (`/camera/image/compressed`, `/vision/objects`, published by the camera
  thread). The callbacks run on that thread; they keep the pair under a lock
  and call `wake()` (which posts a message: thread-safe). The UI thread takes
  the pair with `take()`. No edit of the camera worker was needed: the bus
  already carries the raw frames.
- `draw_marks`: a copy of a frame with filled discs (and numbers) at pixels,
  large enough to survive the terminal's scaling (a 640 px frame is about 60
  cells wide).
- `save_flow`: write a calibration file, asking before replacing one.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np

from app.lab.notes import note
from app.safe_text import shown
from rhino.topics.bus import CAMERA_IMAGE, VISION_OBJECTS, Bus, Envelope
from rhino.topics.vision_messages import CameraFrame, DetectedObject, VisionObjects

if TYPE_CHECKING:
    from app.lab.session import LabSession

Bgr = tuple[int, int, int]
MARK_COLOURS_BGR: tuple[Bgr, ...] = ((255, 0, 255), (0, 255, 255), (0, 255, 0), (255, 255, 0))


@dataclass(frozen=True, eq=False)
class HeldFrame:
    """One camera frame and what the pipeline found in it."""

    image: np.ndarray
    objects: tuple[DetectedObject, ...]

    @property
    def rows_px(self) -> int:
        return int(self.image.shape[0])

    @property
    def cols_px(self) -> int:
        return int(self.image.shape[1])

    def object(self, label: int) -> DetectedObject | None:
        return next((o for o in self.objects if o.label == label), None)


class FrameFeed:
    """The newest (frame, objects) pair from the bus; see the module docstring."""

    def __init__(self, bus: Bus, wake: Callable[[], None]) -> None:
        self._bus = bus
        self._wake = wake
        self._lock = threading.Lock()
        self._newest: HeldFrame | None = None
        self.count = 0  # frames arrived: the second one after a change was read wholly after it
        self._subscription = bus.subscribe(VISION_OBJECTS, self._on_objects, with_latest=True)

    def _on_objects(self, envelope: Envelope) -> None:
        # The camera thread publishes the frame, then its objects: the frame is the latest one.
        frame_env = self._bus.latest(CAMERA_IMAGE)
        objects = envelope.message
        if frame_env is None or not isinstance(frame_env.message, CameraFrame):
            return
        if not isinstance(objects, VisionObjects):
            return
        with self._lock:
            self._newest = HeldFrame(frame_env.message.image_bgr, objects.objects)
            self.count += 1
        self._wake()

    def take(self) -> HeldFrame | None:
        with self._lock:
            held, self._newest = self._newest, None
        return held

    def close(self) -> None:
        self._subscription.close()


def mark_radius_px(image: np.ndarray) -> int:
    """A disc that shows as about one terminal cell: 1/80 of the image's width, at least 3 px.

    >>> mark_radius_px(np.zeros((480, 640, 3), np.uint8))
    8
    """
    return max(3, int(image.shape[1]) // 80)


def draw_marks(
    image: np.ndarray,
    points_rc: Sequence[tuple[float, float]],
    labels: Sequence[str] = (),
    colour_bgr: Bgr | Sequence[Bgr] = MARK_COLOURS_BGR[0],
    radius_px: int | None = None,
) -> np.ndarray:
    """A copy of `image` (BGR or grey) with a filled disc at each (row, col), labelled if given.

    >>> out = draw_marks(np.zeros((40, 40), np.uint8), [(20, 20)], radius_px=3)
    >>> out.shape, tuple(int(v) for v in out[20, 20]), tuple(int(v) for v in out[0, 0])
    ((40, 40, 3), (255, 0, 255), (0, 0, 0))
    """
    out = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR) if image.ndim == 2 else np.array(image[:, :, :3])
    radius = radius_px or mark_radius_px(out)
    colours = [colour_bgr] if isinstance(colour_bgr[0], int) else list(colour_bgr)
    for i, (row, col) in enumerate(points_rc):
        centre = (int(round(col)), int(round(row)))
        colour = tuple(int(v) for v in colours[i % len(colours)])
        cv2.circle(out, centre, radius, (0, 0, 0), -1)
        cv2.circle(out, centre, max(1, radius - 2), colour, -1)
        if i < len(labels) and labels[i]:
            cv2.putText(out, labels[i], (centre[0] + radius + 2, centre[1] + radius), cv2.FONT_HERSHEY_SIMPLEX,
                        radius / 10, colour, max(1, radius // 3), cv2.LINE_AA)
    return out


def calibration_path(settings: object) -> Path:
    """The file the wizards save into: the app's `calibration_path` setting, or the default one."""
    path = getattr(settings, "calibration_path", None)
    if path:
        return Path(path).expanduser()
    from vision.calibration.file import default_calibration_path

    return default_calibration_path()


def existing_calibration(path: Path):
    """(the calibration in `path` or None, the reason it did not load or "")."""
    from rhino.errors import RhinoError
    from vision.calibration.file import load_calibration

    if not path.exists():
        return None, ""
    try:
        return load_calibration(path), ""
    except (RhinoError, OSError, ValueError) as exc:
        return None, str(exc)


# ---------------------------------------------------------------- the pendant's keys over a wizard
def _pendant_bindings():
    from textual.binding import Binding

    from app import keymap

    out = [Binding(k, f"jog('{m}', {sign})", show=False)
           for m, keys in keymap.JOG_KEYS.items() for k, sign in zip(keys, (1, -1), strict=True)]
    out += [Binding(keymap.GRIP_OPEN_KEY, "pendant('ungrip')", show=False),
            Binding(keymap.GRIP_CLOSE_KEY, "pendant('grip')", show=False),
            Binding(keymap.SLOW_KEY, "slow", show=False)]
    return out


PENDANT_BINDINGS = _pendant_bindings()


class PendantKeys:
    """The pendant's jog, grip and slow keys on a wizard: the session's own commands (each press
    recorded as the pendant's), at the pendant's steps; the slow key is the wizard's own (it
    starts at normal). A joint limit is said as the pendant says it (app/screens/main.py)."""

    lab: LabSession
    jog_slow = False
    _last_jog_note = ""  # a held key repeats the limit's note many times a second: logged once

    def action_jog(self, motor: str, sign: int) -> None:
        from app.panes.pendant import NORMAL_JOG_COUNTS, SLOW_JOG_COUNTS

        limit = self.lab.jog(motor, sign * (SLOW_JOG_COUNTS if self.jog_slow else NORMAL_JOG_COUNTS))
        if limit and limit != self._last_jog_note:
            note(self.lab, f"[yellow]{shown(limit)}[/]")
            self.notify(shown(limit.split(": ", 1)[-1]), title="Joint limit", severity="warning")
        self._last_jog_note = limit
        if trimmed := self.lab.take_jog_trim_note():
            note(self.lab, f"[dim]{shown(trimmed)}[/]")

    def action_pendant(self, action: str) -> None:
        """grip | ungrip: the session's command (its failure comes back as the robot's event)."""
        getattr(self.lab, action)()

    def action_slow(self) -> None:
        self.jog_slow = not self.jog_slow
        self.notify(f"jog {'slow: 1 count' if self.jog_slow else 'normal: 10 counts'} a press")


# ---------------------------------------------------------------- saving
def save_calibration_flow(screen, *, rows_px: int, cols_px: int, block_top_cm: float,
                          world=None, intrinsics=None) -> None:
    """Write the calibration file, keeping the part this wizard did not make from the file there.

    An existing file is replaced only after the user says yes (`ConfirmScreen`);
    one that does not load is named with its reason in the question. On
    success it is the session's calibration at once (`CalibrationSession.use`: the main screen,
    listening, shows it; the wizard stays open) and `screen.saved` names the file, which the
    wizard's `dismiss` returns.
    """
    from app.screens.confirm import ConfirmScreen
    from rhino.errors import RhinoError
    from vision.calibration.file import default_calibration_path, new_calibration, save_calibration

    path = calibration_path(screen.lab.settings)
    old, problem = existing_calibration(path)
    if old is not None:
        # The other wizard's part stays, if it was made at this image size.
        same_size = (old.rows_px, old.cols_px) == (rows_px, cols_px)
        if world is None and same_size:
            world = old.world
        if intrinsics is None and same_size:
            intrinsics = old.intrinsics
    try:
        cal = new_calibration(world, rows_px, cols_px, block_top_cm, intrinsics)
    except RhinoError as exc:
        screen.notify(f"not saved: {shown(exc)}", severity="error", timeout=10)
        return

    def write(yes: bool | None = True) -> None:
        if not yes:
            screen.notify(f"not saved: {shown(path)} is unchanged")
            return
        try:
            if path == default_calibration_path():
                path.parent.mkdir(parents=True, exist_ok=True)  # the user config folder, made on first use
            save_calibration(cal, path, overwrite=True)
        except (RhinoError, OSError) as exc:
            screen.notify(f"not saved: {shown(exc)}", severity="error", timeout=10)
            return
        screen.notify(f"saved {shown(path)}")
        screen.saved = path
        screen.lab.calibration.use(cal, path)

    if not path.exists():
        write()
        return
    if problem:
        question = f"{path} exists but does not load ({problem}). Replace it?"
    else:
        kept = [name for name, part in (("the world model", world), ("the intrinsics", intrinsics)) if part]
        question = (f"{path} exists (saved {old.created}). Replace it? "
                    f"The new file holds {' and '.join(kept) or 'nothing'}.")
    screen.app.push_screen(ConfirmScreen(question, yes="Replace"), write)

"""The session's calibration (lab 6): the file loaded at start, what the Vision pane maps with it.

A plain object (no textual). `load()` reads the file the settings name, or
the default one in the user config folder; a missing default file is simply
"no calibration", and a file that does not load is not fatal: `problem` keeps
the reason (which file, which key) for the Vision pane to show. `use()` puts a
new calibration in place (a wizard saved one) and tells the listeners (`listen`:
the main screen shows it, a wizard has only the session). Each calibration in use is
published on the bus (`calibration_messages`), so the recording keeps what the
session used.

>>> from rhino.topics.bus import Bus
>>> cal = CalibrationSession(Path("/no/such/calibration.toml"), Bus())
>>> cal.load(); cal.calibration is None, cal.problem
(True, '/no/such/calibration.toml: no such file; the app runs without a calibration')
>>> cal.image_to_world(240, 320) is None
True
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from rhino.errors import RhinoError
from rhino.topics.bus import Bus

if TYPE_CHECKING:
    from vision.calibration.file import Calibration

CALIBRATE_CLI = "rhino-lab calibrate world --pairs FILE.csv --out FILE"


class CalibrationSession:
    """The calibration in use (or why there is none); see the module docstring."""

    def __init__(self, path: Path | None, bus: Bus) -> None:
        self.requested_path = path  # None: the default file, if there is one
        self.bus = bus
        self.path: Path | None = None  # the file the calibration in use came from
        self.calibration: Calibration | None = None
        self.problem = ""  # why the file did not load ("" when it did, or there is none)
        self._listeners: list[Callable[[Calibration, Path | None], None]] = []

    def listen(self, listener: Callable[[Calibration, Path | None], None]) -> None:
        """`listener(calibration, path)` after each `use()`, on the thread that called it."""
        self._listeners.append(listener)

    def load(self) -> None:
        """Read the calibration file (not fatal: a problem is kept in `problem`)."""
        path = self.requested_path
        if path is None:
            from vision.calibration.file import default_calibration_path

            path = default_calibration_path()
            if not path.exists():
                return  # no default file: no calibration, and nothing wrong
        if not path.is_file():
            what = "no such file" if not path.exists() else "not a file"
            self.problem = f"{path}: {what}; the app runs without a calibration"
            return
        from vision.calibration.file import load_calibration

        try:
            calibration = load_calibration(path)
        except (RhinoError, OSError, ValueError) as exc:
            self.problem = f"{exc}; the app runs without a calibration"
            return
        self.calibration, self.path, self.problem = calibration, path, ""

    def use(self, calibration: Calibration, path: Path | None = None) -> None:
        """A new calibration from now on (a wizard made or saved it); published at once."""
        self.calibration, self.path, self.problem = calibration, path, ""
        self.publish()
        for listener in list(self._listeners):
            listener(calibration, path)

    def publish(self) -> None:
        """The calibration in use onto the bus (the recorder keeps it)."""
        if self.calibration is None:
            return
        from vision.calibration.file import calibration_messages

        for topic, message in calibration_messages(self.calibration):
            self.bus.publish(topic, message)

    # ------------------------------------------------------------ reading
    @property
    def maps_world(self) -> bool:
        return self.calibration is not None and self.calibration.world is not None

    @property
    def intrinsics(self):
        return None if self.calibration is None else self.calibration.intrinsics

    @property
    def block_top_cm(self) -> float | None:
        return None if self.calibration is None else self.calibration.block_top_cm

    def image_to_world(self, row: float, col: float) -> tuple[float, float] | None:
        """World (x_w, y_w) cm of a pixel at the block-top plane, or None without a world model."""
        if self.calibration is None or self.calibration.world is None:
            return None
        x_cm, y_cm = self.calibration.image_to_world(row, col)
        return float(x_cm), float(y_cm)

    def world_point(self, row: float, col: float) -> tuple[float, float]:
        """`image_to_world`, for a caller that checked `maps_world` (RhinoError without a world model)."""
        point = self.image_to_world(row, col)
        if point is None:
            raise RhinoError("no calibration maps the camera's pixels to the table")
        return point

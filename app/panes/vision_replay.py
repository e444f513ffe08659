"""The Vision pane in a replay: what the live pane showed (a mixin of VisionPane).

The replay's camera (app/lab/replay_camera.py) hands the pane each recorded frame's
`/vision/objects` beside the frame's result (`show_result(result, recorded)`):
the object table lists the recorded objects with the world points the live
calibration gave them, the status the recorded threshold and noise numbers
(and the histogram the recorded one: the JPEG frame's is smoother),
and the source line and the toggles are the ones the live pane had. Frames
of an older recording, whose objects carry no settings, keep the replay's
noise numbers and modes.

>>> from rhino.topics.vision_messages import DetectedObject, VisionObjects
>>> pane = VisionReplay(); pane.recorded = VisionObjects(
...     (DetectedObject(1, 100.0, 200.5, 1500, "#ff0000", (30.0, 2.5)),), 146, source="cam",
...     min_area_px=157, noise_count=179)
>>> pane.recorded_rows(30)
[('  1', ' [rgb(255,0,0)]██[/]', '  1500', ' 100.0', ' 200.5', '   30.0', '    2.5')]
"""

from __future__ import annotations

import numpy as np


def swatch(bgr: tuple[int, int, int]) -> str:
    """An object's colour as a two-cell swatch."""
    return f"[rgb({bgr[2]},{bgr[1]},{bgr[0]})]██[/]"


def hex_swatch(colour: str) -> str:
    """A recorded object's colour ("#rrggbb", as app.camera.vision_message writes it) as its swatch.

    >>> hex_swatch("#0080ff"), hex_swatch("")
    ('[rgb(0,128,255)]██[/]', '  ')
    """
    try:
        r, g, b = (int(colour[i : i + 2], 16) for i in (1, 3, 5))
    except ValueError:
        return "  "
    return swatch((b, g, r))


def object_cells(label: int, swatch_text: str, area_px: int, row: float, col: float,
                 world_xy_cm: tuple[float, float] | None) -> tuple[str, ...]:
    """One row of the object table (right-aligned; "-" without a world point)."""
    x, y = (f"{world_xy_cm[0]:7.1f}", f"{world_xy_cm[1]:7.1f}") if world_xy_cm else ("      -",) * 2
    return (f"{label:3d}", " " + swatch_text, f"{area_px:6d}", f"{row:6.1f}", f"{col:6.1f}", x, y)


class VisionReplay:
    """See the module docstring. Needs VisionPane's `recorded` and, for the modes, its toggles."""

    recorded = None  # the shown frame's VisionObjects in a replay (None: live)

    def _shown_numbers(self, r) -> tuple[int | None, int, int, int]:
        """Threshold, object count, noise threshold and noise count: the recorded ones in a replay."""
        rec = self.recorded
        if rec is None:
            return r.threshold, r.object_count, r.min_area_px, r.noise_count
        settings = rec.settings_recorded
        return (rec.threshold, len(rec.objects), rec.min_area_px if settings else r.min_area_px,
                rec.noise_count if settings and rec.noise_count is not None else r.noise_count)

    def shown_histogram(self, r):
        """The grey histogram: the recorded one in a replay (the JPEG frame's differs)."""
        rec = self.recorded
        if rec is not None and len(rec.histogram) == len(r.histogram):
            return np.asarray(rec.histogram, np.int64)
        return r.histogram

    def recorded_rows(self, limit: int) -> list[tuple[str, ...]]:
        """The object table's rows of the recorded objects, with the live world points."""
        return [object_cells(o.label, hex_swatch(o.colour), o.area_px, o.centroid_row, o.centroid_col,
                             o.world_xy_cm) for o in self.recorded.objects[:limit]]

    def _show_recorded_modes(self, rec) -> None:
        """The source line and the toggles as the live pane had them at that frame."""
        self.source = rec.source
        self.roi_on = rec.roi_rc is not None
        self.color_mode = rec.color_mode
        self.undistort_on = rec.undistort
        self.threshold_mode, self.objects_filter = rec.threshold_mode, rec.objects_filter

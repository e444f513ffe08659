"""The camera of a replay: the recorded frames at the playhead, shown as the live pane showed them.

`ReplayFrameSource` is a `FrameSource` for the app's `CameraWorker`: the
replay's bus callbacks hand it each recorded `/camera/image/compressed`
frame with the `/vision/objects` published after it (a seek puts the pair
at the new playhead, from `VisionIndex.at`), and `read()` hands the newest
pair to the worker. `ReplayCameraWorker` runs the frame through the pipeline
with the settings the live pipeline used (`replay_params`: its threshold,
noise threshold, ROI and modes; the frames are JPEG, so Otsu on them would
not give the live threshold), for the four views; the pane shows the
recorded objects, numbers and source line beside them. It publishes nothing:
the recorded frames and objects are on the replay's bus already.

`VisionIndex` keeps the times of the recorded frames and objects and the
recorded calibrations (`/vision/table_calibration`, `/vision/table_homography`,
`/camera/calibration`), so the pane maps pixels with the calibration of that
moment, not the user's current one. A recording made before the pane's
settings were recorded still replays (the objects and threshold are there):
`VisionIndex.missing` says what is not.

>>> import numpy as np
>>> from rhino.topics.vision_messages import VisionObjects
>>> source = ReplayFrameSource()
>>> source.hold(np.zeros((4, 6, 3), np.uint8), 5_000)
>>> source.put_held(VisionObjects((), 120, source="synthetic camera (simulator)"))
>>> frame = source.read(); frame.image.shape, frame.t_ns, frame.index, source.recorded_for(frame).threshold
((4, 6, 3), 5000, 1, 120)
>>> source.close(); source.read() is None
True
"""

from __future__ import annotations

import bisect
import threading
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from app.lab.camera import CameraWorker
from recordings.codec import DecodeError, decode, known_schema
from recordings.reader import RawMessage, Recording
from rhino.errors import RhinoError
from rhino.topics.bus import (
    CAMERA_CALIBRATION,
    CAMERA_IMAGE,
    TABLE_CALIBRATION,
    TABLE_HOMOGRAPHY,
    VISION_OBJECTS,
)
from rhino.topics.vision_messages import VisionObjects
from vision.errors import VisionError
from vision.params import ThresholdMode, VisionParams
from vision.sources import Frame

if TYPE_CHECKING:
    from vision.calibration.intrinsics import Intrinsics

DESCRIPTION = "camera"  # the source line until a recorded frame names the live one
CALIBRATION_TOPICS = (TABLE_CALIBRATION, TABLE_HOMOGRAPHY, CAMERA_CALIBRATION)


def replay_params(recorded: VisionObjects | None, base: VisionParams, intrinsics=None) -> VisionParams:
    """The parameters that redo a recorded frame the way the live pipeline did.

    The recorded threshold is fixed (Otsu on the JPEG frame differs by a few
    grey levels), and so is the noise threshold; the ROI and the modes are the
    recorded ones. An older recording (no settings) fixes only the threshold.

    >>> rec = VisionObjects((), 146, source="cam", min_area_px=157, roi_rc=(10, 20, 400, 600), color_mode=True)
    >>> p = replay_params(rec, VisionParams())
    >>> p.fixed_threshold, p.min_area_px, p.roi_rc, p.color_mode
    (146, 157, (10, 20, 400, 600), True)
    >>> replay_params(VisionObjects((), 146), VisionParams(roi_rc=(0, 0, 9, 9))).roi_rc
    (0, 0, 9, 9)
    >>> replay_params(None, VisionParams()) == VisionParams()
    True
    """
    if recorded is None:
        return base
    changes: dict = {}
    mode = recorded.threshold_mode if recorded.settings_recorded else base.threshold_mode
    if mode == "otsu" or (mode == "background" and not (base.background and base.background.learned)):
        # Without the learned background the recorded threshold stands in for the mask.
        mode = "otsu"
        changes["fixed_threshold"] = (recorded.fixed_threshold if recorded.fixed_threshold is not None
                                      else recorded.threshold)
    changes["threshold_mode"] = mode
    if recorded.settings_recorded:
        changes.update(
            min_area_px=recorded.min_area_px, roi_rc=recorded.roi_rc, color_mode=recorded.color_mode,
            objects=recorded.objects_filter, max_area_px=recorded.max_area_px,
            block_edge_px=recorded.block_edge_px,
            undistort=intrinsics if recorded.undistort else None,
        )
    try:
        return replace(base, **changes)
    except VisionError:  # recorded values the pipeline now refuses: the threshold alone
        return replace(base, fixed_threshold=changes["fixed_threshold"]) if "fixed_threshold" in changes else base


def shown_params(recorded: VisionObjects | None, used: VisionParams) -> VisionParams:
    """The parameters the live pane named (its table's title): `used` without the fixed threshold
    and noise threshold `replay_params` put in for the replay.

    >>> rec = VisionObjects((), 146, source="cam", min_area_px=157)
    >>> shown_params(rec, replay_params(rec, VisionParams())).mode_text
    'global Otsu, any objects'
    """
    if recorded is None:
        return used
    return replace(used, fixed_threshold=recorded.fixed_threshold,
                   min_area_px=None if recorded.min_area_auto else recorded.min_area_px,
                   threshold_mode=cast(ThresholdMode, recorded.threshold_mode) if recorded.settings_recorded
                   else used.threshold_mode)


@dataclass(frozen=True)
class RecordedFrame:
    """A recorded frame (BGR) at its log time, with the objects found in it (None: not recorded)."""

    image_bgr: np.ndarray
    log_time_ns: int
    objects: VisionObjects | None


class ReplayFrameSource:
    """The newest recorded frame and its objects, handed over once; `read()` waits for the next."""

    description = DESCRIPTION

    def __init__(self, wait_s: float = 0.1) -> None:
        self.wait_s = wait_s
        self._lock = threading.Condition()
        self._frame: Frame | None = None
        self._held: tuple[np.ndarray, int] | None = None
        self._recorded: dict[int, VisionObjects | None] = {}
        self._count = 0
        self._closed = False
        self.intrinsics: Intrinsics | None = None  # the recorded intrinsics, for a frame recorded undistorted

    def hold(self, image_bgr: np.ndarray, log_time_ns: int) -> None:
        """A recorded frame reached the playhead: shown once its objects follow (`put_held`)."""
        with self._lock:
            self._held = (image_bgr, log_time_ns)

    def put_held(self, objects: VisionObjects) -> None:
        """The recorded objects of the held frame reached the playhead: the pair is shown."""
        with self._lock:
            held, self._held = self._held, None
        if held is not None:
            self.put(held[0], held[1], objects)

    def put(self, image_bgr: np.ndarray, log_time_ns: int, objects: VisionObjects | None = None) -> None:
        """A frame (and its recorded objects, if any) to show now (any thread)."""
        with self._lock:
            self._count += 1
            self._frame = Frame(image_bgr, log_time_ns, self._count, DESCRIPTION)
            self._recorded = {self._count: objects}  # only the newest is ever read
            self._lock.notify_all()

    def recorded_for(self, frame: Frame) -> VisionObjects | None:
        with self._lock:
            return self._recorded.get(frame.index)

    def read(self) -> Frame | None:
        """The newest frame not yet read; waits for one (None once closed: the worker ends)."""
        with self._lock:
            while self._frame is None and not self._closed:
                self._lock.wait(self.wait_s)
            frame, self._frame = self._frame, None
        return frame

    def take(self) -> None:
        """Forget a frame not yet read or held (a seek back before the first frame)."""
        with self._lock:
            self._frame = self._held = None

    def close(self) -> None:
        with self._lock:
            self._closed = True
            self._lock.notify_all()


class ReplayCameraWorker(CameraWorker):
    """The app's camera worker on a `ReplayFrameSource`: each frame redone with its recorded settings."""

    def __init__(self, source: ReplayFrameSource, *args, **kwargs) -> None:
        super().__init__(lambda: source, None, *args, **kwargs)
        self.replay_source = source

    def _frame_params(self, frame: Frame, params: VisionParams) -> VisionParams:
        return replay_params(self.replay_source.recorded_for(frame), params, self.replay_source.intrinsics)

    def _recorded(self, frame: Frame) -> VisionObjects | None:
        return self.replay_source.recorded_for(frame)

    def _shown(self, frame: Frame, result):
        recorded = self.replay_source.recorded_for(frame)
        if recorded is None:
            return result
        return replace(result, params=shown_params(recorded, result.params),
                       min_area_auto=recorded.min_area_auto if recorded.settings_recorded else result.min_area_auto)


class VisionIndex:
    """The recording's frames, objects and calibrations by time; see the module docstring."""

    def __init__(self, path: str | Path) -> None:
        self.recording = Recording.open(path)
        self._lock = threading.Lock()  # the seeking (UI) thread and the first frame's lookup
        self._times: dict[str, list[int]] = {CAMERA_IMAGE: [], VISION_OBJECTS: []}
        self._calibrations: dict[str, list[tuple[int, object]]] = {t: [] for t in CALIBRATION_TOPICS}
        for raw in self.recording.iter_messages((CAMERA_IMAGE, VISION_OBJECTS, *CALIBRATION_TOPICS)):
            if raw.topic in self._times:
                self._times[raw.topic].append(raw.log_time_ns)
            elif (message := _decoded(raw)) is not None:
                self._calibrations[raw.topic].append((raw.log_time_ns, message))
        self.has_objects = bool(self._times[VISION_OBJECTS])
        first = self._message(VISION_OBJECTS, self._times[VISION_OBJECTS][0]) if self.has_objects else None
        self.first_source = first.source if first is not None and first.settings_recorded else ""
        self.missing = ""
        if first is not None and not first.settings_recorded:
            self.missing = (f"this recording's {VISION_OBJECTS} has no pipeline settings (made before they "
                            "were recorded): the Vision pane shows the recorded objects and threshold, "
                            "with the noise numbers and modes of the replay")

    def close(self) -> None:
        self.recording.close()

    def _message(self, topic: str, at_ns: int):
        with self._lock:
            for raw in self.recording.iter_messages((topic,), start_ns=at_ns, end_ns=at_ns + 1):
                if (message := _decoded(raw)) is not None:
                    return message
        return None

    def _newest_time(self, topic: str, t: int) -> int | None:
        times = self._times[topic]
        i = bisect.bisect_left(times, t) - 1
        return times[i] if i >= 0 else None

    def at(self, t: int) -> RecordedFrame | None:
        """What the live pane showed just before log time `t`: the newest frame whose objects were
        published before `t` (a recording without objects: the newest frame), or None."""
        frame_before = t
        objects = None
        if self.has_objects:
            objects_t = self._newest_time(VISION_OBJECTS, t)
            if objects_t is None:
                return None
            objects = self._message(VISION_OBJECTS, objects_t)
            frame_before = objects_t + 1  # the frame published just before its objects
        frame_t = self._newest_time(CAMERA_IMAGE, frame_before)
        frame = None if frame_t is None else self._message(CAMERA_IMAGE, frame_t)
        if frame is None or frame_t is None:
            return None
        return RecordedFrame(frame.image_bgr, frame_t, objects)

    def calibration_at(self, t: int, frame_shape: tuple[int, int] | None = None):
        """The recorded calibration in use just before `t` (a vision.calibration.file.Calibration), or None."""
        from vision.calibration.file import calibration_from_messages

        def newest(topic: str) -> tuple[int, Any] | None:
            entries = self._calibrations[topic]
            i = bisect.bisect_left([e[0] for e in entries], t) - 1
            return entries[i] if i >= 0 else None

        table, homography = newest(TABLE_CALIBRATION), newest(TABLE_HOMOGRAPHY)
        if table is not None and homography is not None:  # the newer one is the one in use
            table, homography = (table, None) if table[0] > homography[0] else (None, homography)
        intrinsics = newest(CAMERA_CALIBRATION)
        try:
            return calibration_from_messages(
                table and table[1], homography and homography[1], intrinsics and intrinsics[1], frame_shape)
        except RhinoError:
            return None


def _decoded(raw: RawMessage):
    if raw.message_encoding != "json" or not known_schema(raw.schema_name):
        return None
    try:
        return decode(raw.schema_name, raw.data)
    except (DecodeError, RhinoError):
        return None

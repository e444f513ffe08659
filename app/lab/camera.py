"""The app's camera: a thread that grabs frames, runs the vision pipeline and publishes both.

    source.read() -> VisionPipeline.process -> bus (/camera/image/compressed,
    /vision/objects) -> `deliver()` (the UI thread takes the newest result)

Nothing here touches a widget. The worker hands each result to `deliver`
(which posts a message: thread-safe, never blocks) and keeps it in a slot
until the UI `take()`s it; a result replaced in the slot before the UI took
it counts as dropped. `stats()` says how many frames were produced,
processed, taken and dropped, which is how "keeps up at 10 Hz" is measured.

A source that cannot be opened or read is reported through `problem()` with
a message and the thread ends (or, for a bad image in a folder, goes on);
the app keeps running either way.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

from rhino.errors import RhinoError
from rhino.topics.bus import CAMERA_IMAGE, VISION_OBJECTS, Bus
from rhino.topics.vision_messages import CameraFrame, DetectedObject, VisionObjects
from vision.pipeline import VisionParams, VisionPipeline, VisionResult, analyze
from vision.sources import SYNTHETIC_RATE_HZ, Frame, FrameSource, ImageFolderSource

NO_CAMERA = ("off", "none")
ToWorld = Callable[[float, float], "tuple[float, float] | None"]


@dataclass(frozen=True)
class CameraStats:
    """Frame counts since the camera started, and the pipeline's time per frame."""

    produced: int = 0  # frames read from the source
    processed: int = 0  # frames through the pipeline and onto the bus
    taken: int = 0  # results the UI took to show
    dropped: int = 0  # results replaced before the UI took them
    late_ticks: int = 0  # periods skipped because a frame took longer than one period
    process_ms_total: float = 0.0
    process_ms_max: float = 0.0

    @property
    def process_ms_mean(self) -> float:
        return self.process_ms_total / self.processed if self.processed else 0.0

    def describe(self) -> str:
        """One line for the pane.

        >>> CameraStats(10, 10, 9, 1, 0, 50.0, 8.0).describe()
        'frames 10 read, 10 processed, 9 shown, 1 dropped; pipeline 5.0 ms (max 8.0)'
        """
        return (
            f"frames {self.produced} read, {self.processed} processed, {self.taken} shown, "
            f"{self.dropped} dropped; pipeline {self.process_ms_mean:.1f} ms "
            f"(max {self.process_ms_max:.1f})"
        )


@dataclass(frozen=True, eq=False)
class CameraResult:
    """One processed frame: the frame and what the pipeline found in it."""

    frame: Frame
    result: VisionResult
    recorded: VisionObjects | None = None  # in a replay: what the live pipeline found (app/lab/replay_camera.py)


def vision_message(result: VisionResult, to_world: ToWorld | None = None, source: str = "camera") -> VisionObjects:
    """The /vision/objects message of a result: each object's id, centroid, area and colour,
    and its world (x_w, y_w) in cm when a calibration (`to_world`) maps pixels; with what the
    Vision pane shows beside them (the camera's `source`, the noise numbers, the modes), so a
    replay shows what the live pane showed.

    >>> import numpy as np; from vision.pipeline import analyze
    >>> img = np.full((40, 60, 3), 230, np.uint8); img[10:20, 5:25] = 30
    >>> m = vision_message(analyze(img), source="synthetic camera (simulator)")
    >>> m.threshold, len(m.objects), m.source, m.min_area_auto, m.noise_count, m.roi_rc
    (129, 1, 'synthetic camera (simulator)', True, 0, None)
    """
    def world(obj) -> tuple[float, float] | None:
        return None if to_world is None else to_world(*obj.centroid_rc)

    p = result.params

    return VisionObjects(
        tuple(
            DetectedObject(
                label=obj.id,
                centroid_row=float(obj.centroid_rc[0]),
                centroid_col=float(obj.centroid_rc[1]),
                area_px=int(obj.area_px),
                colour="#{2:02x}{1:02x}{0:02x}".format(*obj.color_bgr),
                world_xy_cm=world(obj),
            )
            for obj in result.objects
        ),
        result.threshold,
        source=source,
        min_area_px=int(result.min_area_px),
        min_area_auto=result.min_area_auto,
        noise_count=int(result.noise_count),
        threshold_mode=p.threshold_mode,
        objects_filter=p.objects,
        color_mode=p.color_mode,
        roi_rc=None if p.roi_rc is None else _roi(result.roi_rc),
        undistort=p.undistort is not None,
        fixed_threshold=p.fixed_threshold,
        max_area_px=p.max_area_px,
        block_edge_px=p.block_edge_px,
        histogram=tuple(int(v) for v in result.histogram),
    )


def _roi(roi_rc: tuple[int, int, int, int]) -> tuple[int, int, int, int]:
    r0, c0, r1, c1 = (int(v) for v in roi_rc)
    return r0, c0, r1, c1


class CameraWorker:
    """Reads a source at `rate_hz` on its own thread; see the module docstring.

    `open_source` is called on the thread (a camera can take a while to open);
    `deliver()` and `problem(text)` are called on the thread too.
    """

    def __init__(
        self,
        open_source: Callable[[], FrameSource],
        bus: Bus | None,
        deliver: Callable[[], None],
        problem: Callable[[str], None],
        params: VisionParams | None = None,
        rate_hz: float = SYNTHETIC_RATE_HZ,
        frame_id: str = "camera",
    ) -> None:
        self._open_source = open_source
        self._bus = bus
        self._deliver = deliver
        self._problem = problem
        self._pipeline = VisionPipeline(params)
        self.period_s = 1.0 / rate_hz
        self.frame_id = frame_id
        self.description = "camera"
        # The pane's name of the source (its first line), recorded with each frame's objects.
        self.source_label = ""
        # Pixel -> world (x_w, y_w) cm with the session's calibration, or None (set by the UI;
        # read once a frame, a plain attribute swap).
        self.to_world: ToWorld | None = None
        self._lock = threading.Lock()
        self._slot: CameraResult | None = None
        self._stats = CameraStats()
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._redo = False
        self._thread: threading.Thread | None = None
        self.running = False
        # Cleared while nobody looks at the camera: reading and analysing frames at
        # 10 Hz costs about a fifth of a core, which an idle app should not spend.
        self._active = threading.Event()
        self._active.set()

    # ------------------------------------------------------------ UI side
    def pause(self) -> None:
        """Stop reading frames (they are neither shown nor recorded) until `resume()`."""
        self._active.clear()

    def resume(self) -> None:
        self._active.set()

    @property
    def active(self) -> bool:
        return self._active.is_set()
    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="camera", daemon=True)
        self.running = True
        self._thread.start()

    def stop(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        self._wake.set()
        self._active.set()
        if self._thread is not None:
            self._thread.join(timeout_s)

    def take(self) -> CameraResult | None:
        """The newest result not yet taken, or None."""
        with self._lock:
            item, self._slot = self._slot, None
            if item is not None:
                self._stats = replace(self._stats, taken=self._stats.taken + 1)
            return item

    def stats(self) -> CameraStats:
        with self._lock:
            return self._stats

    @property
    def params(self) -> VisionParams:
        with self._lock:
            return self._pipeline.params

    def set_params(self, **changes) -> VisionParams:
        """New pipeline parameters from the next frame on (a finished source redoes its last)."""
        with self._lock:
            self._pipeline.set_params(**changes)
            self._redo = True
            params = self._pipeline.params
        self._wake.set()
        return params

    # ------------------------------------------------------------ camera thread
    def _run(self) -> None:
        try:
            source = self._open_source()
        except RhinoError as exc:
            self.running = False
            self._problem(f"no camera: {exc}")
            return
        except Exception as exc:  # noqa: BLE001 - OpenCV can raise anything; the app goes on
            self.running = False
            self._problem(f"no camera: {type(exc).__name__}: {exc}")
            return
        self.description = source.description
        try:
            self._loop(source)
        except Exception as exc:  # noqa: BLE001 - a bug or an odd frame: say so, the app goes on
            self._problem(f"the camera stopped: {type(exc).__name__}: {exc}")
        finally:
            source.close()
            self.running = False

    def _loop(self, source: FrameSource) -> None:
        next_s = time.monotonic()
        last: Frame | None = None
        ended = False
        while not self._stop.is_set():
            if not self._active.is_set():
                self._active.wait()
                next_s = time.monotonic()  # a pause is not a run of missed ticks
                continue
            if ended:
                # A finished source (one image, the end of a video) is redone when
                # the parameters change, so the pane still answers the controls.
                self._wake.wait()
                self._wake.clear()
                if self._stop.is_set():
                    return
                with self._lock:
                    redo, self._redo = self._redo, False
                if redo and last is not None:
                    self._process(last, count_read=False)
                continue
            try:
                frame = source.read()
            except RhinoError as exc:
                self._problem(str(exc))
                if not isinstance(source, ImageFolderSource):
                    return  # a camera that stopped giving frames: nothing more to read
                self._stop.wait(self.period_s)  # a bad image in a folder: go on with the next
                continue
            if frame is None:
                ended = True
                self._problem(f"{source.description}: end of the frames; showing the last one")
                continue
            last = frame
            self._process(frame, count_read=True)
            next_s += self.period_s
            now = time.monotonic()
            if now > next_s:
                # A frame took longer than a period: skip the ticks missed, count them.
                missed = int((now - next_s) / self.period_s) + 1
                with self._lock:
                    self._stats = replace(self._stats, late_ticks=self._stats.late_ticks + missed)
                next_s += missed * self.period_s
            self._stop.wait(max(0.0, next_s - time.monotonic()))

    def _process(self, frame: Frame, count_read: bool) -> None:
        t0 = time.perf_counter()
        try:
            result = self._analyze(frame)
        except RhinoError as exc:
            self._problem(f"{frame.source}: {exc}")
            return
        if self._bus is not None:
            self._bus.publish(CAMERA_IMAGE, CameraFrame(frame.image, self.frame_id))
            self._bus.publish(VISION_OBJECTS, vision_message(result, self.to_world, self.source_label or self.description))
        ms = (time.perf_counter() - t0) * 1e3
        with self._lock:
            s = self._stats
            dropped = s.dropped + (1 if self._slot is not None else 0)
            self._slot = CameraResult(frame, self._shown(frame, result), self._recorded(frame))
            self._stats = replace(
                s,
                produced=s.produced + (1 if count_read else 0),
                processed=s.processed + 1,
                dropped=dropped,
                process_ms_total=s.process_ms_total + ms,
                process_ms_max=max(s.process_ms_max, ms),
            )
        self._deliver()

    def _analyze(self, frame: Frame) -> VisionResult:
        # The pipeline's colour memory is only touched here, on this thread; the
        # lock guards the parameters the UI changes.
        with self._lock:
            params = self._frame_params(frame, self._pipeline.params)
            memory = self._pipeline.memory
        result = analyze(frame.image, params, memory)
        with self._lock:
            self._pipeline.memory = result.color_memory
            self._pipeline.last = result
        return result

    # A replay's worker (app/lab/replay_camera.py) redoes each frame with its recorded settings.
    def _frame_params(self, frame: Frame, params: VisionParams) -> VisionParams:
        return params

    def _recorded(self, frame: Frame) -> VisionObjects | None:
        return None

    def _shown(self, frame: Frame, result: VisionResult) -> VisionResult:
        return result


def recording_source(path: str) -> FrameSource:
    """The camera frames of a recording (.mcap), decoded as they are read."""
    import base64
    import json

    from recordings.reader import open_recording
    from rhino.topics.bus import CAMERA_IMAGE
    from vision.errors import VisionError
    from vision.sources import RecordedFrameSource

    recording = open_recording(path)
    topic = recording.summary.topics.get(CAMERA_IMAGE)
    if topic is None or topic.count == 0:
        recording.close()
        raise VisionError(f"{path}: the recording has no camera frames ({CAMERA_IMAGE})")

    def frames():
        try:
            for message in recording.iter_messages([CAMERA_IMAGE]):
                try:
                    data = base64.b64decode(json.loads(message.data)["data"])
                except (ValueError, KeyError, TypeError):
                    data = b""  # RecordedFrameSource says which frame is unreadable
                yield message.log_time_ns, data
        finally:
            recording.close()

    return RecordedFrameSource(frames(), f"recording {path}")


@dataclass(frozen=True)
class CameraPlan:
    """How the app's camera starts: what opens the source, its name, the board's ROI if known."""

    open: Callable[[], FrameSource]
    description: str
    board_roi_rc: tuple[int, int, int, int] | None = None


def camera_plan(spec: str, simulator, config) -> CameraPlan:
    """The camera for `--camera SPEC`: "synthetic" is the simulator's world (or, on a real
    robot, the default scene); anything else is a device, folder, image, video or .mcap."""
    from vision.scene import default_scene
    from vision.sim_view import SimulatedView, board_roi_rc
    from vision.sources import SyntheticCamera, open_source

    if spec == "synthetic":
        if simulator is not None:
            view = SimulatedView(simulator, config)
            return CameraPlan(lambda: SyntheticCamera(view.scene), "synthetic camera (simulator)",
                              view.board_roi_rc())
        scene = default_scene()
        return CameraPlan(lambda: SyntheticCamera(scene), "synthetic camera (demo scene)",
                          board_roi_rc(scene))
    if spec.lower().endswith(".mcap"):
        return CameraPlan(lambda: recording_source(spec), f"recording {spec}")
    return CameraPlan(lambda: open_source(spec), spec)

"""Camera sources: the synthetic camera, a real camera, a folder of images, a video, a recording.

Every source hands out `Frame`s through `read()`, which returns None at the
end of a finite source. A missing camera or an unreadable file raises
`VisionError` with a message naming it, so the caller shows the message and
keeps running. (Frames go on the bus as `rhino.topics.vision_messages.CameraFrame`; the
recording encodes them as foxglove.CompressedImage.)
"""

from __future__ import annotations

import os
import stat
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np

from rhino.files import GIB, MIB, check_input_file, open_input_file, read_input_bytes
from vision.cv_types import u8
from vision.errors import VisionError
from vision.image_header import MAX_IMAGE_SIDE_PX, check_image_bytes
from vision.scene import Scene, default_scene
from vision.synthetic import render_scene
from vision.threshold import BgrImage

# FFmpeg (inside OpenCV) prints its own complaints about a broken video to the
# terminal; our VisionError says it instead. Read when the first video opens.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm")
VIDEO_SUFFIXES = (".mp4", ".avi", ".mkv", ".mov", ".webm", ".mjpg", ".mjpeg")
SYNTHETIC_RATE_HZ = 10.0  # the lab camera's rate (appendix C.1.1)
IMAGE_FILE_MAX_BYTES = 256 * MIB  # an 8192 x 8192 BMP is 192 MiB; a camera's PNG a few MiB
VIDEO_FILE_MAX_BYTES = 64 * GIB  # frames are decoded one at a time: only a sanity bound


@dataclass(frozen=True, eq=False)
class Frame:
    """One camera image (BGR) with its time (ns, on the session clock) and origin."""

    image: BgrImage
    t_ns: int
    index: int
    source: str


class FrameSource(Protocol):
    """What the app reads frames from."""

    description: str

    def read(self) -> Frame | None: ...

    def close(self) -> None: ...


def _now_ns() -> int:
    return time.monotonic_ns()


@contextmanager
def _quiet_opencv() -> Iterator[None]:
    """Silence OpenCV's own warnings while opening a capture: they would land on the
    terminal (and over the app's screen); our VisionError says what went wrong instead."""
    logging = getattr(getattr(cv2, "utils", None), "logging", None)
    if logging is None:
        yield
        return
    level = logging.getLogLevel()
    logging.setLogLevel(logging.LOG_LEVEL_ERROR)
    try:
        yield
    finally:
        logging.setLogLevel(level)


def load_image(path: str | Path) -> BgrImage:
    """Read an image file as BGR; VisionError (naming the file) if it cannot be.

    Regular files only, at most IMAGE_FILE_MAX_BYTES, and no larger than any
    camera (checked from the header, before decoding).

    >>> load_image("/no/such.png")
    Traceback (most recent call last):
    ...
    vision.errors.VisionError: /no/such.png: cannot read the image: No such file or directory
    >>> load_image("/dev/zero")
    Traceback (most recent call last):
    ...
    vision.errors.VisionError: /dev/zero: a character device, not a file (expected an image file)
    """
    data = read_input_bytes(path, "the image", "an image file", VisionError, IMAGE_FILE_MAX_BYTES)
    if not data:
        raise VisionError(f"{path}: the file is empty (expected an image file)")
    return decode_image(data, str(path))


def decode_image(data: bytes, name: str) -> BgrImage:
    """Encoded image bytes as a BGR image; VisionError naming `name` if they are not one.

    >>> decode_image(cv2.imencode(".png", np.zeros((2, 3), np.uint8))[1].tobytes(), "x").shape
    (2, 3, 3)
    >>> decode_image(b"", "frame 3")
    Traceback (most recent call last):
    ...
    vision.errors.VisionError: frame 3: no image data
    """
    if not data:
        raise VisionError(f"{name}: no image data")
    check_image_bytes(data, name)
    try:
        # imdecode (not imread) so that OpenCV prints no warning of its own.
        image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    except cv2.error as exc:
        if "CV_IO_MAX_IMAGE" in str(exc):  # a format whose header we do not read
            raise VisionError(
                f"{name}: larger than any camera this lab uses "
                f"(limit {MAX_IMAGE_SIDE_PX} x {MAX_IMAGE_SIDE_PX} px)"
            ) from None
        image = None
    if image is None or image.size == 0:
        raise VisionError(f"{name}: not an image OpenCV can read (PNG, JPEG, BMP, TIFF, ...)")
    return u8(image)  # IMREAD_COLOR: 8-bit BGR


def _check_frame_size(width_px: float, height_px: float, name: str) -> None:
    if width_px > MAX_IMAGE_SIDE_PX or height_px > MAX_IMAGE_SIDE_PX:
        raise VisionError(
            f"{name}: {int(width_px)} x {int(height_px)} px frames are larger than any camera "
            f"this lab uses (limit {MAX_IMAGE_SIDE_PX} x {MAX_IMAGE_SIDE_PX})"
        )


class SyntheticCamera:
    """The simulated world's overhead camera: renders a scene with fresh noise each frame.

    `scene` is a Scene or a callable returning the current one (the simulator's
    world), or anything else that draws itself with `render(rng)`, such as the
    intrinsics wizard's `vision.calibration.chessboard.ChessboardScene`. Frames are stamped on `clock_ns` (monotonic by default).
    `read()` renders at once; the caller paces it at `rate_hz` (a timer in the
    app), so tests never sleep.

    >>> cam = SyntheticCamera(seed=1)
    >>> f = cam.read(); f.image.shape, f.index
    ((480, 640, 3), 0)
    """

    def __init__(
        self,
        scene: Scene | Callable[[], Scene] | None = None,
        seed: int | None = None,
        rate_hz: float = SYNTHETIC_RATE_HZ,
        clock_ns: Callable[[], int] = _now_ns,
    ) -> None:
        self._scene = scene if scene is not None else default_scene()
        self._rng = np.random.default_rng(seed)
        self.rate_hz = rate_hz
        self._clock_ns = clock_ns
        self._index = 0
        self.description = "synthetic camera"

    @property
    def scene(self) -> Scene:
        return self._scene() if callable(self._scene) else self._scene

    def set_scene(self, scene: Scene | Callable[[], Scene]) -> None:
        self._scene = scene

    def read(self) -> Frame:
        scene = self.scene
        image = scene.render(self._rng) if hasattr(scene, "render") else render_scene(scene, self._rng)
        frame = Frame(image, self._clock_ns(), self._index, self.description)
        self._index += 1
        return frame

    def close(self) -> None:
        pass


class _CaptureSource:
    """Shared by the device camera and the video file: a cv2.VideoCapture."""

    def __init__(self, capture: cv2.VideoCapture, description: str, clock_ns) -> None:
        self._capture = capture
        self.description = description
        self._clock_ns = clock_ns
        self._index = 0

    def _grab(self) -> BgrImage | None:
        ok, image = self._capture.read()
        if not ok or image is None or image.size == 0:
            return None
        _check_frame_size(image.shape[1], image.shape[0], self.description)
        return u8(image)

    def close(self) -> None:
        self._capture.release()


class DeviceCamera(_CaptureSource):
    """A real camera through cv2.VideoCapture: an index (0, 1, ...) or a device path."""

    def __init__(self, device: int | str = 0, clock_ns: Callable[[], int] = _now_ns) -> None:
        if isinstance(device, str) and not device.isdigit():
            try:
                mode = os.stat(device).st_mode
            except OSError:
                raise VisionError(f"camera {device}: no such device") from None
            if not stat.S_ISCHR(mode):  # a FIFO or a file would block or never be a camera
                raise VisionError(f"camera {device}: not a camera device (expected /dev/videoN)")
        target = int(device) if isinstance(device, str) and device.isdigit() else device
        with _quiet_opencv():
            capture = cv2.VideoCapture(target)
            opened = capture.isOpened()
        if not opened:
            capture.release()
            raise VisionError(
                f"camera {device}: cannot be opened (is it plugged in, and not in use "
                "by another program?)"
            )
        super().__init__(capture, f"camera {device}", clock_ns)

    def read(self) -> Frame:
        image = self._grab()
        if image is None:
            raise VisionError(f"{self.description}: gave no frame (disconnected?)")
        frame = Frame(image, self._clock_ns(), self._index, self.description)
        self._index += 1
        return frame


class VideoFileSource(_CaptureSource):
    """The frames of a video file, timed by their position in the video."""

    def __init__(self, path: str | Path) -> None:
        path = Path(path)
        with open_input_file(path, "the video", "a video file", VisionError, VIDEO_FILE_MAX_BYTES) as f:
            # OpenCV opens the file again by name: hand it the file already checked
            # (on Linux), so nothing swapped in meanwhile (a FIFO) can hang it.
            fd_path = Path(f"/proc/self/fd/{f.fileno()}")
            with _quiet_opencv():
                capture = cv2.VideoCapture(str(fd_path if fd_path.exists() else path))
                opened = capture.isOpened()
        if not opened:
            capture.release()
            raise VisionError(f"{path}: not a video OpenCV can read")
        try:
            _check_frame_size(capture.get(cv2.CAP_PROP_FRAME_WIDTH),
                              capture.get(cv2.CAP_PROP_FRAME_HEIGHT), str(path))
        except VisionError:
            capture.release()
            raise
        super().__init__(capture, str(path), _now_ns)

    def read(self) -> Frame | None:
        image = self._grab()
        if image is None:
            if self._index == 0:
                raise VisionError(f"{self.description}: no frame could be decoded "
                                  "(a corrupt or empty video?)")
            return None
        # After a read, the position is the time stamp of the frame just decoded.
        t_ms = self._capture.get(cv2.CAP_PROP_POS_MSEC)
        frame = Frame(image, int(t_ms * 1e6), self._index, self.description)
        self._index += 1
        return frame


class ImageFolderSource:
    """The images of a folder in name order, one frame each, `period_ns` apart."""

    def __init__(self, folder: str | Path, period_ns: int = int(1e9 / SYNTHETIC_RATE_HZ)) -> None:
        folder = Path(folder)
        if not folder.is_dir():
            raise VisionError(f"{folder}: no such folder")
        try:
            self.files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        except OSError as exc:
            raise VisionError(f"{folder}: cannot list the folder: {exc.strerror or exc}") from None
        if not self.files:
            raise VisionError(f"{folder}: no images ({', '.join(IMAGE_SUFFIXES)})")
        self.description = str(folder)
        self._period_ns = period_ns
        self._index = 0

    def read(self) -> Frame | None:
        """The next image; an unreadable one raises VisionError, and the next read goes on."""
        if self._index >= len(self.files):
            return None
        index = self._index
        self._index += 1
        image = load_image(self.files[index])
        return Frame(image, index * self._period_ns, index, str(self.files[index]))

    def close(self) -> None:
        pass


class SingleImageSource:
    """One image file: one frame, then the end."""

    def __init__(self, path: str | Path) -> None:
        self._image: BgrImage | None = load_image(path)
        self.description = str(path)

    def read(self) -> Frame | None:
        image, self._image = self._image, None
        return None if image is None else Frame(image, 0, 0, self.description)

    def close(self) -> None:
        self._image = None


class RecordedFrameSource:
    """Frames from a recording: (t_ns, encoded image bytes) pairs, decoded as read.

    The recording reader (recordings/) supplies the pairs, so this package
    needs no knowledge of the file format.
    """

    def __init__(self, messages: Iterable[tuple[int, bytes]], description: str = "recording"):
        self._messages: Iterator[tuple[int, bytes]] = iter(messages)
        self.description = description
        self._index = 0

    def read(self) -> Frame | None:
        item = next(self._messages, None)
        if item is None:
            return None
        t_ns, data = item
        index = self._index
        self._index += 1
        image = decode_image(data, f"{self.description}: frame {index}")
        return Frame(image, int(t_ns), index, self.description)

    def close(self) -> None:
        pass


def open_source(spec: str, seed: int | None = None) -> FrameSource:
    """A source from a name: "synthetic", a camera index or /dev/video path, a folder, a video.

    >>> open_source("synthetic").description
    'synthetic camera'
    >>> open_source("/no/such/thing")
    Traceback (most recent call last):
    ...
    vision.errors.VisionError: /no/such/thing: no camera, folder, image or video of that name
    """
    if spec == "synthetic":
        return SyntheticCamera(seed=seed)
    if spec.isdigit():
        return DeviceCamera(spec)
    try:
        mode = os.stat(spec).st_mode
    except (OSError, ValueError):
        if spec.startswith("/dev/"):
            return DeviceCamera(spec)  # says "no such device"
        raise VisionError(f"{spec}: no camera, folder, image or video of that name") from None
    if stat.S_ISCHR(mode):
        return DeviceCamera(spec)
    if stat.S_ISDIR(mode):
        return ImageFolderSource(spec)
    if Path(spec).suffix.lower() in IMAGE_SUFFIXES:
        return SingleImageSource(spec)
    # A video file, or refused with the message every input file gets (a FIFO, a socket).
    check_input_file(spec, "the video", "a camera, a folder, an image or a video file",
                     VisionError, VIDEO_FILE_MAX_BYTES)
    return VideoFileSource(spec)

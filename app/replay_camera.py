"""The camera of a replay: the recorded frames at the playhead, never a live camera.

`ReplayFrameSource` is a `FrameSource` for the app's `CameraWorker`: the
replay's bus callback `put()`s each recorded `/camera/image/compressed`
frame (a seek puts the frame at the new playhead), and `read()` hands the
newest one to the worker, which runs the same pipeline the live session ran
and shows the result in the Vision pane (it publishes nothing: the recorded
frames and objects are on the replay's bus already).

>>> import numpy as np
>>> source = ReplayFrameSource()
>>> source.put(np.zeros((4, 6, 3), np.uint8), 5_000)
>>> frame = source.read(); frame.image.shape, frame.t_ns, frame.index
((4, 6, 3), 5000, 1)
>>> source.close(); source.read() is None
True
"""

from __future__ import annotations

import threading

import numpy as np

from vision.sources import Frame

DESCRIPTION = "recorded camera (replay)"


class ReplayFrameSource:
    """The newest recorded frame, handed over once; `read()` waits for the next (see above)."""

    description = DESCRIPTION

    def __init__(self, wait_s: float = 0.1) -> None:
        self.wait_s = wait_s
        self._lock = threading.Condition()
        self._frame: Frame | None = None
        self._count = 0
        self._closed = False

    def put(self, image_bgr: np.ndarray, log_time_ns: int) -> None:
        """A recorded frame reached the playhead (any thread)."""
        with self._lock:
            self._count += 1
            self._frame = Frame(image_bgr, log_time_ns, self._count, DESCRIPTION)
            self._lock.notify_all()

    def read(self) -> Frame | None:
        """The newest frame not yet read; waits for one (None once closed: the worker ends)."""
        with self._lock:
            while self._frame is None and not self._closed:
                self._lock.wait(self.wait_s)
            frame, self._frame = self._frame, None
        return frame

    def take(self) -> None:
        """Forget a frame not yet read (a seek back before the first frame)."""
        with self._lock:
            self._frame = None

    def close(self) -> None:
        with self._lock:
            self._closed = True
            self._lock.notify_all()


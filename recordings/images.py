"""Camera frames <-> JPEG/PNG bytes for `foxglove.CompressedImage`.

OpenCV (a dependency of the project) does the codec work; it is imported
on first use so that reading a recording without images never loads it.

>>> import numpy as np
>>> img = np.zeros((4, 6, 3), np.uint8); img[1, 2] = (10, 20, 30)
>>> data = encode_image(img, "png")
>>> data[:4], bool((decode_image(data) == img).all())
(b'\\x89PNG', True)
"""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np

from recordings.errors import RecordingError


def encode_image(image_bgr: np.ndarray, fmt: str, jpeg_quality: int = 75, png_compression: int = 3) -> bytes:
    """BGR (or grey) uint8 pixels to JPEG or PNG bytes."""
    import cv2

    if fmt == "jpeg":
        params = [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)]
        ext = ".jpg"
    elif fmt == "png":
        params = [cv2.IMWRITE_PNG_COMPRESSION, int(png_compression)]
        ext = ".png"
    else:
        raise RecordingError(f"image format {fmt!r}: expected 'jpeg' or 'png'")
    ok, buf = cv2.imencode(ext, np.ascontiguousarray(image_bgr), params)
    if not ok:
        raise RecordingError(f"OpenCV could not encode a {image_bgr.shape} image as {fmt}")
    return buf.tobytes()


def decode_image(data: bytes) -> np.ndarray:
    """JPEG/PNG (or any format OpenCV reads) bytes to BGR uint8 pixels."""
    import cv2

    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise RecordingError(f"{len(data)} bytes of image data that OpenCV cannot decode")
    return image


class RecentFrames:
    """The bytes made of the last few frames, by frame and key (one lock: a second encoder
    of the same frame waits for the first, then takes its bytes). The recorder and the live
    server encode each camera frame once between them.

    >>> import numpy as np
    >>> frame, calls = np.zeros((8, 8, 3), "uint8"), []
    >>> cache = RecentFrames()
    >>> make = lambda: calls.append(1) or b"jpeg"
    >>> cache.bytes_of(frame, 5, make), cache.bytes_of(frame, 5, make), len(calls)
    (b'jpeg', b'jpeg', 1)
    """

    def __init__(self, size: int = 4) -> None:
        self.size = size
        self._lock = threading.Lock()
        self._entries: list[tuple[object, object, bytes]] = []  # the frame is kept: its id stays its own

    def bytes_of(self, frame: object, key: object, make: Callable[[], bytes]) -> bytes:
        with self._lock:
            for k, kept, data in self._entries:
                if kept is frame and k == key:
                    return data
            data = make()
            self._entries = [(key, frame, data), *self._entries[: self.size - 1]]
            return data

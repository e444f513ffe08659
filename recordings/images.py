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

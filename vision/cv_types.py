"""OpenCV's results typed as the numpy arrays they are.

OpenCV's stubs give every result as `MatLike` (any array, any element type), but
the call fixes the type: a uint8 image stays uint8, CV_32S labels are int32,
`Rodrigues` and `undistortPoints` of float64 give float64. These say so to the
type checker; each returns the very array it is given, and refuses (TypeError)
one of another type rather than convert it.

>>> a = np.zeros((2, 2), np.uint8)
>>> u8(a) is a, i32(np.zeros(2, np.int32)).dtype
(True, dtype('int32'))
>>> f64(a)
Traceback (most recent call last):
...
TypeError: expected a float64 array from OpenCV, got uint8
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray


def _checked(array: Any, dtype: type[np.generic]) -> Any:
    if array.dtype != dtype:
        raise TypeError(f"expected a {np.dtype(dtype).name} array from OpenCV, got {array.dtype}")
    return array


def u8(array: Any) -> NDArray[np.uint8]:
    """A uint8 image from OpenCV (an 8-bit input's result)."""
    return _checked(array, np.uint8)


def i32(array: Any) -> NDArray[np.int32]:
    """CV_32S labels or integer points from OpenCV."""
    return _checked(array, np.int32)


def f32(array: Any) -> NDArray[np.float32]:
    """A float32 result (boxPoints, a float32 input's result)."""
    return _checked(array, np.float32)


def f64(array: Any) -> NDArray[np.float64]:
    """A float64 result (a float64 input's result)."""
    return _checked(array, np.float64)

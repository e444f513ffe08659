"""The lab's values <-> Foxglove's JSON values: the small conversions the codec shares.

Lengths: the lab's centimetres are Foxglove's metres (`vec_m`, `vec_cm`);
rotations are `{x, y, z, w}` quaternions (`quat`, `unquat`); times are
`{sec, nsec}` (`stamp`); colours are `{r, g, b, a}` in 0-1 (`rgba`). The
per-schema encoders and decoders in `recordings.codec` are built from these.

>>> vec_m((100.0, 50.0, 0.0))
{'x': 1.0, 'y': 0.5, 'z': 0.0}
>>> vec_cm({"x": 1.0, "y": 0.5, "z": 0.0})
(100.0, 50.0, 0.0)
"""

from __future__ import annotations

from typing import Any

from rhino.numbers import CM_PER_M


def stamp(log_time_ns: int) -> dict[str, int]:
    """ns -> Foxglove's `{sec, nsec}`.

    >>> stamp(1_500_000_001)
    {'sec': 1, 'nsec': 500000001}
    """
    sec, nsec = divmod(int(log_time_ns), 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def vec_m(v_cm: tuple[float, ...]) -> dict[str, float]:
    return {"x": v_cm[0] / CM_PER_M, "y": v_cm[1] / CM_PER_M, "z": v_cm[2] / CM_PER_M}


def vec_cm(v: dict[str, float]) -> tuple[float, float, float]:
    return (float(v["x"]) * CM_PER_M, float(v["y"]) * CM_PER_M, float(v["z"]) * CM_PER_M)


def quat(q: tuple[float, ...]) -> dict[str, float]:
    return {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}


def unquat(q: dict[str, float]) -> tuple[float, float, float, float]:
    return (float(q["x"]), float(q["y"]), float(q["z"]), float(q["w"]))


def floats(v: Any) -> tuple[float, ...]:
    return tuple(float(x) for x in v)


def int_or_none(v: Any) -> int | None:
    return None if v is None else int(v)


def rgba(bgr: tuple[int, int, int]) -> dict[str, float]:
    return {"r": bgr[2] / 255, "g": bgr[1] / 255, "b": bgr[0] / 255, "a": 1.0}

"""A Foxglove client's target points: read strictly, and only the latest one kept.

`parse_target_point` takes a geometry_msgs/PointStamped or a foxglove.Point3 in
JSON whose x, y and z are JSON numbers (not strings, not booleans), finite, in
metres, and within `rhino.numbers.LENGTH_CM` once in cm; anything else is a
ValueError saying what is expected, and nothing moves.

`TargetMailbox` is a one-slot mailbox: a new target replaces the one waiting
(a burst of 2,000 is one move, not 2,000 queued), and `drop(client)` forgets
the waiting target of a client that left.

>>> parse_target_point(b'{"header": {"frame_id": "world"}, "point": {"x": 0.3, "y": -0.05, "z": 0.1}}')
(30.0, -5.0, 10.0)
>>> parse_target_point(b'{"x": 0.3, "y": 0, "z": 0.1}')
(30.0, 0.0, 10.0)
>>> parse_target_point(b'{"point": {"x": "0.3", "y": 0, "z": 0.1}}')
Traceback (most recent call last):
ValueError: x is the string '0.3'; a target point needs x, y and z as JSON numbers in metres (a geometry_msgs/PointStamped or a foxglove.Point3 in JSON), e.g. {"point": {"x": 0.3, "y": 0.05, "z": 0.1}}
>>> parse_target_point(b'{"x": true, "y": 0, "z": 0.1}')
Traceback (most recent call last):
ValueError: x is true (a boolean); a target point needs x, y and z as JSON numbers in metres (a geometry_msgs/PointStamped or a foxglove.Point3 in JSON), e.g. {"point": {"x": 0.3, "y": 0.05, "z": 0.1}}
>>> parse_target_point(b'{"x": NaN, "y": 0, "z": 0.1}')
Traceback (most recent call last):
ValueError: x = nan is not a finite number; expected a length from -1000 to 1000 cm
>>> parse_target_point(b'{"x": 0.3, "y": 0, "z": 1e999}')
Traceback (most recent call last):
ValueError: z = inf is not a finite number; expected a length from -1000 to 1000 cm
>>> parse_target_point(b'{"x": 0.3, "y": 12, "z": 0.1}')
Traceback (most recent call last):
ValueError: y = 12 m is out of range; expected a length from -1000 to 1000 cm
>>> box = TargetMailbox()
>>> box.put(1, (1.0, 2.0, 3.0)); box.put(1, (4.0, 5.0, 6.0))
>>> box.take(timeout_s=0), box.replaced
((1, (4.0, 5.0, 6.0)), 1)
"""

from __future__ import annotations

import json
import math
import threading

from rhino.numbers import CM_PER_M, LENGTH_CM, short
from rhino.text import visible

MAX_MESSAGE_BYTES = 4096  # a PointStamped is about 100 bytes
_EXPECTED = ("a target point needs x, y and z as JSON numbers in metres (a geometry_msgs/PointStamped or a "
             'foxglove.Point3 in JSON), e.g. {"point": {"x": 0.3, "y": 0.05, "z": 0.1}}')


def _what_it_is(value: object) -> str:
    if isinstance(value, bool):
        return f"{json.dumps(value)} (a boolean)"
    if isinstance(value, str):
        return f"the string '{visible(value, 40)}'"
    if value is None:
        return "null"
    return f"a JSON {type(value).__name__.replace('dict', 'object').replace('list', 'array')}"


def _coordinate_cm(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{name} is {_what_it_is(value)}; {_EXPECTED}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(LENGTH_CM.problem(name, value))
    if abs(value) > LENGTH_CM.high / CM_PER_M:  # exact for an int of any size: no float overflow
        # rhino.numbers.short cannot show an int beyond a float; json read it, so str() can.
        shown = f"{short(value)} m" if isinstance(value, float) or abs(value) < 10**15 else \
            f"an integer of {len(str(abs(value)))} digits"
        raise ValueError(f"{name} = {shown} is out of range; expected {LENGTH_CM.describe()}")
    cm = float(value) * CM_PER_M
    return cm + 0.0


def parse_target_point(data: bytes) -> tuple[float, float, float]:
    """A client's point (metres, world frame) as (x, y, z) cm; ValueError says what is wrong."""
    if len(data) > MAX_MESSAGE_BYTES:
        raise ValueError(f"a message of {len(data)} bytes (at most {MAX_MESSAGE_BYTES}); {_EXPECTED}")
    try:
        message = json.loads(data)
    except (ValueError, RecursionError):
        raise ValueError(f"not JSON: {visible(data[:80].decode('utf-8', 'replace'), 80)}; {_EXPECTED}") from None
    point = message.get("point", message) if isinstance(message, dict) else None
    if not isinstance(point, dict):
        raise ValueError(f"the message is {_what_it_is(message)}; {_EXPECTED}")
    missing = [k for k in ("x", "y", "z") if k not in point]
    if missing:
        raise ValueError(f"no {', '.join(missing)}; {_EXPECTED}")
    x_cm, y_cm, z_cm = (_coordinate_cm(k, point[k]) for k in ("x", "y", "z"))
    return (x_cm, y_cm, z_cm)


class TargetMailbox:
    """One waiting target (the latest) for the thread that moves the arm; thread-safe."""

    def __init__(self) -> None:
        self._changed = threading.Condition()
        self._waiting: tuple[int, tuple[float, float, float]] | None = None
        self._closed = False
        self.received = 0
        self.replaced = 0  # targets that a later one replaced before they moved anything

    def put(self, client_id: int, xyz_cm: tuple[float, float, float]) -> None:
        with self._changed:
            self.received += 1
            if self._waiting is not None:
                self.replaced += 1
            self._waiting = (client_id, xyz_cm)
            self._changed.notify_all()

    def take(self, timeout_s: float | None = None) -> tuple[int, tuple[float, float, float]] | None:
        """The waiting target (then none waits), or None when closed or after `timeout_s`."""
        with self._changed:
            self._changed.wait_for(lambda: self._waiting is not None or self._closed, timeout_s)
            got, self._waiting = self._waiting, None
            return None if self._closed else got

    def drop(self, client_id: int) -> bool:
        """Forget `client_id`'s waiting target (it left); True if there was one."""
        with self._changed:
            if self._waiting is not None and self._waiting[0] == client_id:
                self._waiting = None
                return True
            return False

    def close(self) -> None:
        with self._changed:
            self._closed = True
            self._changed.notify_all()

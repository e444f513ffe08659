"""Stored JSON read strictly about numbers: NaN and Infinity found, never passed on.

Python's `json` writes NaN and Infinity (and reads them back, and 1e999 as
infinity); JSON has no such numbers, and a view that draws one, or a
comparison that meets one, goes wrong. Every reader of a recording's JSON
(`codec.decode`, `rhino-lab cat`) reads it through `loads_finite`.
"""

from __future__ import annotations

import json
import math
from typing import Any

NOT_FINITE = "not finite values in this message"


def loads_finite(data: bytes | str) -> tuple[Any, int]:
    """Stored JSON, with each NaN or Infinity (Python's json writes and reads them; JSON
    has no such numbers) read as None; and how many there were.

    >>> loads_finite(b'{"a": NaN, "b": [1.5, -Infinity, 1e999], "c": 2}')
    ({'a': None, 'b': [1.5, None, None], 'c': 2}, 3)
    """
    count = 0

    def constant(_name: str) -> None:
        nonlocal count
        count += 1

    def number(text: str) -> float | None:
        nonlocal count
        value = float(text)
        if math.isfinite(value):
            return value
        count += 1  # 1e999 is no NaN token, but as infinite as one
        return None

    value = json.loads(data, parse_constant=constant, parse_float=number)
    return value, count
